#!/usr/bin/env bash
# Every check, in the order a developer wants the answers; CI runs exactly this (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "set-up: Debian packages the Cortex-M images need (installed when missing)"
# As root (CI) a failed set-up stops the checks. Another user cannot install the packages: if
# they are missing, the Cortex-M part (tests/tests/mcu.rs) is skipped, and said so, and every
# other check runs.
mcu=1
if [ "$(id -u)" -eq 0 ]; then
    bash scripts/mcu-setup.sh
elif ! bash scripts/mcu-setup.sh; then
    mcu=0
    echo "check: SKIPPING the Cortex-M images (tests/tests/mcu.rs): not root and the packages above are missing; install them (as root) to run that part too"
fi

step "format"
cargo fmt --all -- --check
cargo fmt --manifest-path embedded/Cargo.toml -- --check

step "layout: no source file of the core longer than 700 lines (one concept a file)"
long=$(find core/src -name '*.rs' -exec wc -l {} + | awk '$2 != "total" && $1 > 700 {print}')
if [ -n "$long" ]; then echo "too long (split by concept):"; echo "$long"; exit 1; fi

step "clippy (all targets, benches included; warnings are errors)"
cargo clippy --workspace --all-targets -- -D warnings

step "tests (unit, property, maps, allocation, CLI, simulator, end-to-end over a pty pair, Cortex-M under QEMU)"
# scripts/run-tests.sh: every test binary of the workspace, several at once (the end-to-end
# binaries wait on real-time ptys, not on a core), then the doc tests.
if [ "$mcu" -eq 1 ]; then
    bash scripts/run-tests.sh --workspace
else
    bash scripts/run-tests.sh --skip mcu --workspace
    echo "check: SKIPPED tests/tests/mcu.rs (the Cortex-M images; see the set-up step)"
fi

step "no_std canaries: isoc-core + khepera-protocol without std or an allocator"
cargo build --manifest-path canary/Cargo.toml
cargo build --manifest-path protocol/canary/Cargo.toml

echo
echo "all checks passed"
