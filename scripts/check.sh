#!/usr/bin/env bash
# Every check, in the order a developer wants the answers; CI runs exactly this (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "set-up: Debian packages the Cortex-M images need (installed when missing)"
bash scripts/mcu-setup.sh

step "format"
cargo fmt --all -- --check
cargo fmt --manifest-path embedded/Cargo.toml -- --check

step "layout: no source file of the core longer than 700 lines (one concept a file)"
long=$(find core/src -name '*.rs' -exec wc -l {} + | awk '$2 != "total" && $1 > 700 {print}')
if [ -n "$long" ]; then echo "too long (split by concept):"; echo "$long"; exit 1; fi

step "clippy (all targets, benches included; warnings are errors)"
cargo clippy --workspace --all-targets -- -D warnings

step "tests (unit, property, maps, allocation, CLI, simulator, end-to-end over a pty pair, Cortex-M under QEMU)"
cargo test --workspace --no-fail-fast

step "no_std canaries: isoc-core + khepera-protocol without std or an allocator"
cargo build --manifest-path canary/Cargo.toml
cargo build --manifest-path protocol/canary/Cargo.toml

echo
echo "all checks passed"
