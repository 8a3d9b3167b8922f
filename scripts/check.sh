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

step "layout: no source file longer than 700 lines (one concept a file, tests in their own files)"
# Files still over the limit, each named with who splits it; every other file of these crates is
# held to 700 lines. Take a file off this list when it is split.
over_limit_allowed=(
)
long=$(find core/src files/src host/src protocol/src firmware-sim/src onboard/src -name '*.rs' \
    -exec wc -l {} + | awk '$2 != "total" && $1 > 700 {print $2 " " $1}' | while read -r f n; do
    allowed=0
    for a in "${over_limit_allowed[@]}"; do [ "$f" = "$a" ] && allowed=1; done
    [ "$allowed" -eq 1 ] || echo "$f: $n lines"
done)
if [ -n "$long" ]; then echo "too long (split by concept):"; echo "$long"; exit 1; fi
for a in "${over_limit_allowed[@]}"; do
    if [ ! -f "$a" ] || [ "$(wc -l <"$a")" -le 700 ]; then
        echo "$a is no longer over 700 lines: take it off over_limit_allowed"; exit 1
    fi
done

step "layout: the simulator does not link the isoc tool (it reads maps and plans with isoc-files)"
if cargo tree -p khepera-sim -e normal,build,dev --prefix none | grep -q '^isoc-host '; then
    echo "khepera-sim depends on isoc-host: read maps and plans with isoc-files"; exit 1
fi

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
