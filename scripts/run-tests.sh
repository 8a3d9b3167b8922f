#!/usr/bin/env bash
# Builds every test binary of the workspace, then runs several binaries at once.
#
#   bash scripts/run-tests.sh [--jobs N] [--skip NAME ...] [CARGO TEST SELECTION ...]
#
# `cargo test` runs its test binaries one after another. Most of our suite's wall time is
# end-to-end tests that drive khepera-sim in real time over ptys: they wait on the wire, not
# on a core, so one binary at a time leaves the machine idle. This script asks cargo for the
# binaries (`cargo test --no-run --message-format=json-render-diagnostics`, the selection given,
# default `--workspace`), starts the longest first, --jobs at a time (default: cores + 1),
# each in its package's directory as cargo would, and prints each binary's output in full when
# it ends, with its wall time. Doc tests run after them with `cargo test --doc`.
# --skip NAME leaves out the test binary of tests/NAME.rs (e.g. `--skip mcu` where the Cortex-M
# packages are missing); the build still builds it.
# Exit status 1 when any binary fails (every binary still runs: no fail-fast), 2 on bad
# arguments.
set -euo pipefail
cd "$(dirname "$0")/.."

JOBS=$(( $(nproc 2>/dev/null || echo 2) + 1 ))
SKIP=""
while [ $# -gt 0 ]; do
    case "$1" in
        --jobs) [ $# -ge 2 ] || { echo "run-tests.sh: --jobs wants a number" >&2; exit 2; }
                JOBS="$2"; shift 2 ;;
        --skip) [ $# -ge 2 ] || { echo "run-tests.sh: --skip wants a test name" >&2; exit 2; }
                SKIP="$SKIP $2"; shift 2 ;;
        *) break ;;
    esac
done
case "$JOBS" in ''|*[!0-9]*|0) echo "run-tests.sh: --jobs wants a whole number from 1, not '$JOBS'" >&2; exit 2 ;; esac
[ $# -gt 0 ] || set -- --workspace

work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

cargo test --no-run --message-format=json-render-diagnostics "$@" >"$work/build.json"

# One line per test binary: "<package dir> <executable>". Only artifacts built with the test
# profile (profile.test true) are test binaries; the khepera-sim and isoc binaries the e2e
# tests drive are built alongside them.
sed -n 's/.*"manifest_path":"\([^"]*\)\/Cargo.toml".*"profile":{[^}]*"test":true[^}]*}.*"executable":"\([^"]*\)".*/\1 \2/p' \
    "$work/build.json" | sort -u >"$work/binaries"
if [ ! -s "$work/binaries" ]; then
    echo "run-tests.sh: cargo built no test binary for: $*" >&2
    exit 1
fi

# The longest first, so the slowest binary is never left to run alone at the end. The order
# is by name (known slow ones first); a binary not listed keeps cargo's order after them.
slow_first="runtime mcu localize drive_margin mission resume safety readme errors all_maps readme_quickstart maps"
ordered="$work/ordered"
: >"$ordered"
for name in $slow_first; do
    grep -E "/deps/${name}-[0-9a-f]+\$" "$work/binaries" >>"$ordered" || true
done
grep -v -x -F -f "$ordered" "$work/binaries" >>"$ordered" || true
for name in $SKIP; do
    if grep -qE "/deps/${name}-[0-9a-f]+\$" "$ordered"; then
        grep -vE "/deps/${name}-[0-9a-f]+\$" "$ordered" >"$ordered.kept" || true
        mv "$ordered.kept" "$ordered"
        echo "run-tests.sh: SKIPPING the test binary $name (--skip)"
    else
        echo "run-tests.sh: --skip $name: no such test binary" >&2
        exit 2
    fi
done

failed="$work/failed"
: >"$failed"
run_one() {
    local dir=$1 exe=$2 log=$3 start end rc
    start=$(date +%s)
    rc=0
    (cd "$dir" && "$exe") </dev/null >"$log" 2>&1 || rc=$?
    end=$(date +%s)
    [ "$rc" -eq 0 ] || echo "$(basename "$exe") ($dir)" >>"$failed"
    {
        printf '\n---- %s (%s), %d s, %s\n' "$(basename "$exe")" "${dir##*/}" $((end - start)) \
            "$([ "$rc" -eq 0 ] && echo ok || echo "FAILED, exit $rc")"
        cat "$log"
    } >"$log.end"
    # Renamed when whole, so the printer never reads half a log.
    mv "$log.end" "$log.done"
}
print_ended() {
    local d
    for d in "$work"/*.log.done; do [ -e "$d" ] && { cat "$d"; rm -f "$d"; }; done
    return 0
}

running=0
i=0
while read -r dir exe; do
    i=$((i + 1))
    if [ "$running" -ge "$JOBS" ]; then
        wait -n || true
        running=$((running - 1))
        print_ended
    fi
    run_one "$dir" "$exe" "$work/$i.log" &
    running=$((running + 1))
done <"$ordered"
while [ "$running" -gt 0 ]; do
    wait -n || true
    running=$((running - 1))
    print_ended
done

echo
echo "==> doc tests"
cargo test --doc --no-fail-fast "$@" || echo "doc tests ($*)" >>"$failed"

if [ -s "$failed" ]; then
    echo
    echo "run-tests.sh: FAILED:"
    sed 's/^/  /' "$failed"
    exit 1
fi
echo "run-tests.sh: every test binary passed ($(wc -l <"$ordered") binaries, $JOBS at a time)"
