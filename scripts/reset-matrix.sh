#!/usr/bin/env bash
# Resets in the middle of moves, on the real programs, over a seed matrix (issue 21, item 9):
# 02_003 planned at 130 mm with --margin 10mm, driven by `isoc send` on
# `khepera-sim --seed S --drop-rate 0.05 --corrupt-rate 0.01 --reset-after N` (contact
# tolerance 0). Every run must either complete without contact or stop the robot with
# "not driven on a guess"; a collision, or any other end, fails the script.
#
#   scripts/reset-matrix.sh                 # seeds 1..10, resets after 100 400 1000 2000 lines
#   SEEDS="7 11 23" RESETS="100" scripts/reset-matrix.sh
#
# The sender's timing is kept faithful to the robot's: at --speedup 5 a 1 ms poll is 5 ms of the
# robot's time and a 20 ms reply timeout 100 ms (at --speedup 50 and the default 10 ms poll the
# simulated robot drives half a second between two polls, which no real link gives).
# Slow (up to two minutes a run: each drives up to the whole mission); the quick in-process
# version is `cargo test -p isoc-e2e --test runtime resets_mid_move` (ISOC_RESET_SEEDS=N for
# more seeds).
set -euo pipefail
cd "$(dirname "$0")/.."
SEEDS=${SEEDS:-$(seq 1 10)}
RESETS=${RESETS:-"100 400 1000 2000"}
cargo build --release -q -p isoc-host -p khepera-sim
ISOC=$PWD/target/release/isoc
SIM=$PWD/target/release/khepera-sim
MAP=$PWD/maps/02_003__300x300.png
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
"$ISOC" plan "$MAP" -w 130mm --margin 10mm -o "$work/plan.json" 2>/dev/null
printf '%-6s %-7s %-10s %-10s %s\n' seed reset end collisions note
bad=0
for seed in $SEEDS; do
  for reset in $RESETS; do
    "$SIM" --pty --map "$MAP" --start-from "$work/plan.json" --speedup 5 --seed "$seed" \
      --drop-rate 0.05 --corrupt-rate 0.01 --reset-after "$reset" >"$work/sim.txt" 2>"$work/sim.err" &
    sim=$!
    for _ in $(seq 100); do grep -q '^pty: ' "$work/sim.txt" 2>/dev/null && break; sleep 0.05; done
    pty=$(sed -n 's/^pty: //p' "$work/sim.txt")
    set +e
    "$ISOC" send "$work/plan.json" --port "$pty" --poll-ms 1 --timeout-ms 20 >/dev/null 2>"$work/send.err"
    code=$?
    set -e
    kill -INT "$sim" 2>/dev/null || true
    wait "$sim" 2>/dev/null || true
    collisions=$(sed -n 's/.* \([0-9]*\) collisions.*/\1/p' "$work/sim.err" | tail -1)
    if [ "$code" = 0 ]; then end=complete
    elif grep -q 'not driven on a guess' "$work/send.err"; then end=stopped
    else end="exit-$code"; fi
    note=$(grep -o 'reset detected during move [0-9]*\|reset during move [0-9]*' "$work/send.err" | head -1 || true)
    printf '%-6s %-7s %-10s %-10s %s\n' "$seed" "$reset" "$end" "${collisions:-?}" "$note"
    if [ "${collisions:-1}" != 0 ] || { [ "$end" != complete ] && [ "$end" != stopped ]; }; then
      bad=$((bad + 1))
      sed 's/^/    /' "$work/send.err" | tail -5
    fi
  done
done
if [ "$bad" != 0 ]; then echo "$bad runs collided or ended otherwise"; exit 1; fi
echo "every run completed without contact or stopped the robot"
