#!/usr/bin/env bash
# One script for every check, used by developers and by CI alike.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo fmt --all -- --check
cargo clippy --workspace --all-targets -- -D warnings
cargo test --workspace
