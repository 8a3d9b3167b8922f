#!/usr/bin/env bash
# Resets in the middle of moves, on the real programs, over a seed matrix (issue 21, item 9):
# 02_003 planned at 130 mm with --margin 10mm, driven by `isoc send` (its defaults, with a
# journal) on `khepera-sim --seed S --drop-rate 0.05 --corrupt-rate 0.01 --reset-after N`
# (contact tolerance 0). Each run ends when `isoc send` stops by itself, or 20 moves after it
# re-based the reset (then it is stopped with SIGINT). Every run must either re-base and drive
# on, or complete, without contact, or stop the robot with "not driven on a guess"; a collision,
# or any other end, fails the script.
#
#   scripts/reset-matrix.sh                 # seeds 1..10, resets after 100 300 600 1000 lines
#   SEEDS="7 11 23" RESETS="100" scripts/reset-matrix.sh
#   ISOC=target/debug/isoc SIM=target/debug/khepera-sim SEEDS=23 scripts/reset-matrix.sh
#
# In real time (no --speedup): what a reset may have hidden is bounded by the sender's clock
# times the robot's top speed, so the simulated robot's clock must run at the sender's.
# Slow (up to a few minutes a run); the quick version, in simulated time, is
# `cargo test -p isoc-e2e --test e2e runtime::resets_mid_move` (ISOC_RESET_SEEDS=N for more seeds).
set -euo pipefail
cd "$(dirname "$0")/.."
SEEDS=${SEEDS:-$(seq 1 10)}
RESETS=${RESETS:-"100 300 600 1000"}
AFTER=${AFTER:-20}
# ISOC and SIM name other builds of the two programs (then nothing is built).
if [ -z "${ISOC:-}" ] || [ -z "${SIM:-}" ]; then
  cargo build --release -q -p isoc-host -p khepera-sim
  ISOC=$PWD/target/release/isoc
  SIM=$PWD/target/release/khepera-sim
fi
MAP=$PWD/maps/02_003__300x300.png
work=$(mktemp -d)
sim=
trap '[ -n "$sim" ] && kill -INT "$sim" 2>/dev/null; rm -rf "$work"' EXIT
"$ISOC" plan "$MAP" -w 130mm --margin 10mm -o "$work/plan.json" 2>/dev/null
printf '%-6s %-7s %-12s %-10s %s\n' seed reset end collisions note
bad=0
for seed in $SEEDS; do
  for reset in $RESETS; do
    rm -f "$work/journal.log"
    "$SIM" --pty --map "$MAP" --start-from "$work/plan.json" --seed "$seed" \
      --drop-rate 0.05 --corrupt-rate 0.01 --reset-after "$reset" >"$work/sim.txt" 2>"$work/sim.err" &
    sim=$!
    for _ in $(seq 100); do grep -q '^pty: ' "$work/sim.txt" 2>/dev/null && break; sleep 0.05; done
    pty=$(sed -n 's/^pty: //p' "$work/sim.txt")
    "$ISOC" send "$work/plan.json" --port "$pty" --journal "$work/journal.log" \
      >/dev/null 2>"$work/send.err" &
    send=$!
    interrupted=no
    while kill -0 "$send" 2>/dev/null; do
      after=$({ sed -n '/robot reset detected during move/,$p' "$work/journal.log" 2>/dev/null || true; } | wc -l)
      if [ "$after" -gt "$AFTER" ]; then
        kill -INT "$send" 2>/dev/null || true
        interrupted=yes
        break
      fi
      sleep 0.2
    done
    set +e
    wait "$send"
    code=$?
    set -e
    kill -INT "$sim" 2>/dev/null || true
    wait "$sim" 2>/dev/null || true
    collisions=$(sed -n 's/.* \([0-9]*\) collisions.*/\1/p' "$work/sim.err" | tail -1)
    if [ "$code" = 0 ]; then end=complete
    elif [ "$code" = 130 ] && [ "$interrupted" = yes ]; then end=driven-on
    elif grep -q 'not driven on a guess' "$work/send.err"; then end=stopped
    else end="exit-$code"; fi
    note=$(grep -o 'reset detected during move [0-9]*\|reset during move [0-9]*' "$work/send.err" | head -1 || true)
    printf '%-6s %-7s %-12s %-10s %s\n' "$seed" "$reset" "$end" "${collisions:-?}" "$note"
    case "$end" in complete | driven-on | stopped) ok=yes ;; *) ok=no ;; esac
    if [ "${collisions:-1}" != 0 ] || [ "$ok" = no ]; then
      bad=$((bad + 1))
      sed 's/^/    /' "$work/send.err" | tail -5
    fi
  done
done
if [ "$bad" != 0 ]; then echo "$bad runs collided or ended otherwise"; exit 1; fi
echo "every run drove on or completed without contact, or stopped the robot"
