#!/usr/bin/env bash
# Builds every test binary of the workspace, then runs several binaries at once.
#
#   bash scripts/run-tests.sh [--jobs N] [--skip NAME ...] [--clippy] [CARGO TEST SELECTION ...]
#
# `cargo test` runs its test binaries one after another. Most of our suite's wall time is
# end-to-end tests that drive khepera-sim in real time over ptys: they wait on the wire, not
# on a core, so one binary at a time leaves the machine idle. This script asks cargo for the
# binaries (`cargo test --no-run --message-format=json-render-diagnostics`, the selection given,
# default `--workspace`), starts the longest first, --jobs at a time (default: cores + 1),
# each in its package's directory as cargo would, and prints each binary's output in full when
# it ends, with its wall time. Doc tests run after them with `cargo test --doc`.
# A package's integration tests are one binary of one module a file (`tests/main.rs`, see
# tests/tests/main.rs): such a binary is run once per module, each in its own process with the
# module's tests named exactly (`--exact`), as when every file was its own binary; its runs are
# named `<binary> <module>`.
# --skip NAME leaves out the test binary NAME or the module NAME of a merged binary (e.g.
# `--skip mcu` where the Cortex-M packages are missing); the build still builds it.
# --clippy: the test build is also clippy's run (scripts/check.sh): the selection's own crates
# are compiled by clippy-driver, as `cargo clippy -- -D warnings` runs it (cargo's
# RUSTC_WORKSPACE_WRAPPER and CLIPPY_ARGS), and the benches are built too (`--bench '*'`, not
# run), so every target `cargo clippy --all-targets` checks is linted, with its warnings as
# errors, in the one compile that the tests need anyway. A separate `cargo clippy` type-checks
# every dependency and every crate of the workspace once more (check metadata is not a build's):
# on a clean target it took 142 CPU-s (rustc user + system: the dependencies' checks 73.6, the
# workspace's lints 30.2, proc macros and build scripts 31.8, which the test build shares). The
# linted build of the workspace's crates took 254 CPU-s against the plain build's 274, and the
# benches 9.7; but clippy-driver compiles at MIR opt level 0 (its lints read unoptimised MIR):
# the CPU-bound end-to-end tests (localize, drive_margin, mission) took 117.9 CPU-s against
# 109.3. The environment is given to these
# cargo calls only, not to the test binaries (tests/tests/mcu.rs builds the Cortex-M images
# with Debian's toolchain, which clippy-driver must not wrap).
# Exit status 1 when any binary fails (every binary still runs: no fail-fast), 2 on bad
# arguments.
set -euo pipefail
cd "$(dirname "$0")/.."

JOBS=$(( $(nproc 2>/dev/null || echo 2) + 1 ))
SKIP=""
CLIPPY=0
while [ $# -gt 0 ]; do
    case "$1" in
        --clippy) CLIPPY=1; shift ;;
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

# The cargo calls' environment: with --clippy, clippy-driver as the workspace's compiler (the
# doc tests' cargo call gets the same, or cargo would rebuild the crates without it).
cargo_env=(env)
if [ "$CLIPPY" -eq 1 ]; then
    driver=$(rustup which clippy-driver 2>/dev/null || command -v clippy-driver || true)
    if [ -z "$driver" ]; then
        echo "run-tests.sh: --clippy: no clippy-driver (rustup component add clippy)" >&2
        exit 2
    fi
    # (cargo clippy's own encoding of `-- -D warnings`: each argument and a separator)
    cargo_env=(env RUSTC_WORKSPACE_WRAPPER="$driver" CLIPPY_ARGS="-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__")
fi

"${cargo_env[@]}" cargo test --no-run --message-format=json-render-diagnostics "$@" >"$work/build.json"
if [ "$CLIPPY" -eq 1 ]; then
    # the benches, linted like every other target (built with the test profile, never run)
    "${cargo_env[@]}" cargo test --no-run --bench '*' "$@"
    echo "run-tests.sh: clippy found nothing (every target, warnings as errors)"
fi

# One line per test binary: "<package dir> <source> <executable>". Only artifacts built with
# the test profile (profile.test true) are test binaries; the khepera-sim and isoc binaries the
# e2e tests drive are built alongside them.
sed -n 's/.*"manifest_path":"\([^"]*\)\/Cargo.toml".*"src_path":"\([^"]*\)".*"profile":{[^}]*"test":true[^}]*}.*"executable":"\([^"]*\)".*/\1 \2 \3/p' \
    "$work/build.json" | sort -u >"$work/binaries"
if [ ! -s "$work/binaries" ]; then
    echo "run-tests.sh: cargo built no test binary for: $*" >&2
    exit 1
fi

# One line per run: "<name> <package dir> <executable> <list of test names, or ->". A merged
# binary (its source a tests/main.rs) is one run per module: the tests whose names start with
# "<module>::", from the binary's own `--list`.
runs="$work/runs"
: >"$runs"
while read -r dir src exe; do
    bin=$(basename "$exe" | sed 's/-[0-9a-f]*$//')
    case "$src" in
        */tests/main.rs)
            (cd "$dir" && "$exe" --list --format terse) </dev/null >"$work/$bin.list"
            sed -n 's/^\([A-Za-z0-9_]*\)::.*: test$/\1/p' "$work/$bin.list" | sort -u >"$work/$bin.modules"
            if [ ! -s "$work/$bin.modules" ]; then
                echo "run-tests.sh: the merged test binary $bin lists no test" >&2
                exit 1
            fi
            if grep -v -E '^[A-Za-z0-9_]+::.*: test$' "$work/$bin.list" | grep -q .; then
                echo "run-tests.sh: $src: tests outside a module (every test of a merged binary is in a module of its own file):" >&2
                grep -v -E '^[A-Za-z0-9_]+::.*: test$' "$work/$bin.list" >&2
                exit 1
            fi
            while read -r m; do
                sed -n "s/^\(${m}::.*\): test\$/\1/p" "$work/$bin.list" >"$work/$bin.$m.tests"
                echo "$m $dir $exe $work/$bin.$m.tests" >>"$runs"
            done <"$work/$bin.modules" ;;
        *) echo "$bin $dir $exe -" >>"$runs" ;;
    esac
done <"$work/binaries"

# The longest first, so the slowest run is never left to run alone at the end. The order is by
# name (known slow ones first); a run not listed keeps cargo's order after them.
slow_first="runtime mcu localize drive_margin mission resume safety readme errors all_maps readme_quickstart maps"
ordered="$work/ordered"
: >"$ordered"
for name in $slow_first; do
    grep -E "^${name} " "$runs" >>"$ordered" || true
done
grep -v -x -F -f "$ordered" "$runs" >>"$ordered" || true
for name in $SKIP; do
    if grep -qE "^${name} " "$ordered"; then
        grep -vE "^${name} " "$ordered" >"$ordered.kept" || true
        mv "$ordered.kept" "$ordered"
        echo "run-tests.sh: SKIPPING the tests $name (--skip)"
    else
        echo "run-tests.sh: --skip $name: no such test binary or module" >&2
        exit 2
    fi
done

failed="$work/failed"
: >"$failed"
run_one() {
    local name=$1 dir=$2 exe=$3 tests=$4 log=$5 start end rc label args=()
    label=$(basename "$exe")
    if [ "$tests" != - ]; then
        label="$label $name"
        mapfile -t args <"$tests"
        args=(--exact "${args[@]}")
    fi
    start=$(date +%s)
    rc=0
    (cd "$dir" && "$exe" "${args[@]}") </dev/null >"$log" 2>&1 || rc=$?
    end=$(date +%s)
    [ "$rc" -eq 0 ] || echo "$label ($dir)" >>"$failed"
    {
        printf '\n---- %s (%s), %d s, %s\n' "$label" "${dir##*/}" $((end - start)) \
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
while read -r name dir exe tests; do
    i=$((i + 1))
    if [ "$running" -ge "$JOBS" ]; then
        wait -n || true
        running=$((running - 1))
        print_ended
    fi
    run_one "$name" "$dir" "$exe" "$tests" "$work/$i.log" &
    running=$((running + 1))
done <"$ordered"
while [ "$running" -gt 0 ]; do
    wait -n || true
    running=$((running - 1))
    print_ended
done

echo
echo "==> doc tests"
"${cargo_env[@]}" cargo test --doc --no-fail-fast "$@" || echo "doc tests ($*)" >>"$failed"

if [ -s "$failed" ]; then
    echo
    echo "run-tests.sh: FAILED:"
    sed 's/^/  /' "$failed"
    exit 1
fi
echo "run-tests.sh: every test binary passed ($(wc -l <"$work/binaries") binaries in $(wc -l <"$ordered") runs, $JOBS at a time)"
