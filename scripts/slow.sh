#!/usr/bin/env bash
# The slow job: what CI (scripts/check.sh) leaves out to stay near ten minutes, run in full.
# Not part of CI; run it before a release, on a quiet machine: a few hours on 2 cores, most of it
# the real-time reset matrix (40 runs of up to a few minutes each).
#
#   bash scripts/slow.sh
#
# - every seed of the end-to-end matrices (ISOC_FULL=1: tests/tests/drive_margin.rs, runtime.rs,
#   localize.rs (03_001);
#   CI keeps one seed of each) and every Cortex-M run (ISOC_MCU_FULL=1: the M3's 03_001 too);
# - a larger in-process reset matrix (ISOC_RESET_SEEDS=60: 360 runs in simulated time);
# - the ignored tests: the core's timings and BCDC's map reports (release), the report of every
#   map's mission (tests/tests/all_maps.rs);
# - issue 24's matrix of `isoc send --localize` (tests/tests/localize_matrix.rs: 150 runs in
#   simulated time, in release: 20-130 s a run on the furnished maps, more on 03_001) and the
#   six start placements (localize_start.rs);
# - issue 24's unmapped box on seeds 1-3, and on seed 2 with the filter's two optional settings
#   (localize_obstacle.rs, ignored; CI drives seed 1);
# - the real-time reset matrix on the real programs (scripts/reset-matrix.sh).
# The peer comparison (scripts/peer/against_the_peer.sh) needs the outside judge and is run on
# its own (docs/bench.md, "Against the peer").
set -euo pipefail
cd "$(dirname "$0")/.."
step() { printf '\n==> %s\n' "$*"; }

step "end-to-end matrices, every seed; every Cortex-M run"
ISOC_FULL=1 ISOC_MCU_FULL=1 ISOC_RESET_SEEDS=60 cargo test -p isoc-e2e --no-fail-fast

step "ignored tests: core timings and map reports (release), every map's mission"
cargo test --release -p isoc-core --lib -- --ignored --nocapture
cargo test -p isoc-e2e --test e2e all_maps:: -- --ignored --nocapture

step "issue 24's localisation matrix (five maps, ten robots, three seeds), six start placements, the box on every seed"
cargo test --release -p isoc-e2e --test e2e localize_matrix:: -- --ignored --nocapture
cargo test -p isoc-e2e --test e2e localize_start:: -- --ignored --nocapture
cargo test -p isoc-e2e --test e2e localize_obstacle:: -- --ignored --nocapture

step "the real-time reset matrix"
bash scripts/reset-matrix.sh

echo
echo "slow job passed"
