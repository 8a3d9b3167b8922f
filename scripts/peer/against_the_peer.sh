#!/usr/bin/env bash
# Reproduces docs/bench.md's "Against the peer" table from a fresh clone: makes the peer's venv
# (setup.sh) when it is missing, then runs host/examples/judge_table.rs with our approaches and
# the two peer variants (body-clear and loose) on the maps, judged by the outside judge.
#
# usage: scripts/peer/against_the_peer.sh --judge DIR --out DIR [--venv DIR] [--reuse]
#            [--approach auto,auto-quick,bcdc] [--repeat 3] [--variants clear,loose]
#            [--time-limit S] [MAP...]                       (default maps: maps/*.png)
#
# --judge: the outside judge's folder (evaluate.py, clearance.py); it is not part of the repo.
# --out: where the plans, the tables (table.md) and the figures (results.json) go. It must be
#   new or empty unless --reuse is given (then the plans already there are judged again, not
#   planned again). --time-limit: seconds a map for the peer's angles (0: none).
# Not part of CI. Run it on a quiet machine for the timings; it plans one map at a time.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
root="$(cd "$here/../.." && pwd)"
judge="" out="" venv="$root/target/peer-venv" reuse="" approach="auto,auto-quick,bcdc"
repeat=3 variants="clear,loose" limit=0 maps=()
die() { echo "error: $*" >&2; exit 2; }
while [ $# -gt 0 ]; do
    case "$1" in
        --judge) judge="${2:?--judge needs a DIR}"; shift 2 ;;
        --out) out="${2:?--out needs a DIR}"; shift 2 ;;
        --venv) venv="${2:?--venv needs a DIR}"; shift 2 ;;
        --reuse) reuse=1; shift ;;
        --approach) approach="${2:?}"; shift 2 ;;
        --repeat) repeat="${2:?}"; shift 2 ;;
        --variants) variants="${2:?}"; shift 2 ;;
        --time-limit) limit="${2:?}"; shift 2 ;;
        -h|--help) sed -n '2,15p' "${BASH_SOURCE[0]}"; exit 0 ;;
        -*) die "unknown option $1" ;;
        *) maps+=("$1"); shift ;;
    esac
done
[ -n "$judge" ] || die "give --judge DIR (the outside judge's folder)"
[ -f "$judge/evaluate.py" ] && [ -f "$judge/clearance.py" ] || die "no evaluate.py and clearance.py in $judge"
[ -n "$out" ] || die "give --out DIR"
if [ -z "$reuse" ] && [ -d "$out" ] && [ -n "$(ls -A "$out")" ]; then
    die "$out is not empty (give --reuse to judge its plans again, or a new --out)"
fi
[ ${#maps[@]} -gt 0 ] || maps=("$root"/maps/*.png)
for p in "$root" "$venv" "$judge" "$out"; do
    case "$p" in *" "*) die "'$p' has a space (judge_table splits the peer's command on spaces)" ;; esac
done
[ -x "$venv/bin/python" ] && "$venv/bin/python" -c 'import coverage_path_planner' 2>/dev/null \
    || "$here/setup.sh" "$venv"
mkdir -p "$out"
lim=""
[ "$limit" = 0 ] || lim=" --time-limit $limit"
peers=()
IFS=',' read -r -a vs <<<"$variants"
for v in "${vs[@]}"; do
    case "$v" in
        clear) peers+=(--peer "peer-clear=$venv/bin/python $here/run_peer.py --force --simplify 0.1$lim") ;;
        loose) peers+=(--peer "peer-loose=$venv/bin/python $here/run_peer.py --force --simplify 1 --loose$lim") ;;
        *) die "unknown variant '$v' (clear, loose)" ;;
    esac
done
cd "$root"
cargo run --release -p isoc-host --example judge_table -- "${maps[@]}" --judge "$judge" \
    --out-dir "$out" --approach "$approach" --repeat "$repeat" ${reuse:+--reuse} \
    "${peers[@]}" --json "$out/results.json" | tee "$out/table.md"
