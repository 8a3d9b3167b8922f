#!/usr/bin/env bash
# Every check, in the order a developer wants the answers; CI runs exactly this (.ci/run).
set -euo pipefail
cd "$(dirname "$0")/.."

# Each step's wall and CPU seconds (the checks' child processes, user + system) are printed
# when the next step starts and at the end: where a CI run's time goes.
step_name="" step_t0=$SECONDS step_cpu0=0
# (`times` in this shell, not in a $(...) subshell, which would see no children of its own.)
times_file=$(mktemp)
prebuild="" prebuild_log=$(mktemp)
# (the background build of the Cortex-M images below, its own process group: stopped with the
# checks when one fails before it has finished)
trap 'rm -f "$times_file" "$prebuild_log"; [ -z "$prebuild" ] || kill -- -"$prebuild" 2>/dev/null || true' EXIT
cpu_now() {
    times >"$times_file"
    cpu=$(awk 'NR == 2 { for (i = 1; i <= 2; i++) { split($i, t, /[ms]/); s += t[1] * 60 + t[2] } print int(s) }' "$times_file")
}
step_end() {
    [ -n "$step_name" ] || return 0
    cpu_now
    printf '==> (%s: %d s wall, %d s CPU)\n' "$step_name" $((SECONDS - step_t0)) $((cpu - step_cpu0))
}
step() {
    step_end
    cpu_now
    step_name=${1:0:60} step_t0=$SECONDS step_cpu0=$cpu
    printf '\n==> %s\n' "$*"
}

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
if [ "$mcu" -eq 1 ]; then
    # The Cortex-M images take minutes of CPU to build (build-std, two targets) and share nothing
    # with the host's build: built from here on in the background, at a lower priority, they
    # fill the cores that the steps below leave idle (the test build's links, its last long
    # crates). tests/tests/mcu.rs runs mcu.sh again, which waits for this one (a lock) and finds
    # the images built; a failure here is reported at the end, and that test fails on it too.
    setsid nice -n 5 bash scripts/mcu.sh --build-only >"$prebuild_log" 2>&1 &
    prebuild=$!
    echo "check: building the Cortex-M images in the background (scripts/mcu.sh --build-only, pid $prebuild)"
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

step "layout: every test file is in a test binary; a target left out of \`cargo test\` has no tests"
# A package's test files may be modules of one binary (tests/main.rs, `#[path = "x.rs"] mod x;`
# lines) with `autotests = false`: a file added to tests/ and named nowhere would be a test that
# runs nowhere. And a lib or bin with `test = false` (no test binary to link) must hold no test.
targets=$(cargo metadata --no-deps --format-version 1 | grep -o '{"kind":\[[^]]*\][^{}]*}')
in_binary=$(printf '%s\n' "$targets" | grep '"kind":\["test"\]' \
    | sed 's/.*"src_path":"\([^"]*\)".*/\1/' | while read -r root; do
    echo "$root"
    # the modules of a merged binary, by their #[path] or by their name beside the root
    sed -n 's/^#\[path = "\([^"]*\)"\]$/\1/p; s/^mod \([a-z0-9_]*\);$/\1.rs/p' "$root" \
        | while read -r m; do echo "$(dirname "$root")/$m"; done
done | sort -u)
lost=""
for f in $(git ls-files --cached --others --exclude-standard -- '*/tests/*.rs' | grep -E '^[^/]+/tests/[^/]+\.rs$'); do
    grep -qxF "$(pwd)/$f" <<<"$in_binary" || lost="$lost $f"
done
if [ -n "$lost" ]; then
    echo "in no test binary (add a #[path] mod line to the package's tests/main.rs, or a [[test]]):$lost"
    exit 1
fi
untested=$(printf '%s\n' "$targets" | grep -E '"kind":\["(lib|bin)"\]' | grep ',"test":false' \
    | sed 's/.*"kind":\["\([a-z]*\)"\].*"src_path":"\([^"]*\)".*/\1 \2/' | while read -r kind src; do
    # a lib: its whole folder; a bin: its file, which must declare no module files of its own
    if [ "$kind" = lib ]; then
        grep -rlE '#\[(test|cfg\(test\))\]' "$(dirname "$src")" || true
    else
        grep -lE '#\[(test|cfg\(test\))\]|^[[:space:]]*(pub )?mod [a-z0-9_]+;' "$src" || true
    fi
done)
if [ -n "$untested" ]; then
    echo "tests (or module files) in a target with test = false, which cargo test never runs:"
    echo "$untested"
    exit 1
fi

step "layout: the simulator does not link the isoc tool (it reads maps and plans with isoc-files)"
if cargo tree -p khepera-sim -e normal,build,dev --prefix none | grep -q '^isoc-host '; then
    echo "khepera-sim depends on isoc-host: read maps and plans with isoc-files"; exit 1
fi

step "clippy (all targets, benches included; warnings are errors) and the tests (unit, property, maps, allocation, CLI, simulator, end-to-end, Cortex-M under QEMU)"
# scripts/run-tests.sh: every test binary of the workspace, several at once (the end-to-end
# binaries wait on real-time ptys, not on a core), then the doc tests. --clippy: its test
# build is clippy's run too (clippy-driver compiles the workspace's crates, -D warnings, the
# benches built as well), so clippy costs its lints and not a type-check of every crate and
# dependency of its own; a lint stops the checks before a test runs.
if [ "$mcu" -eq 1 ]; then
    bash scripts/run-tests.sh --clippy --workspace
else
    bash scripts/run-tests.sh --clippy --skip mcu --workspace
    echo "check: SKIPPED tests/tests/mcu.rs (the Cortex-M images; see the set-up step)"
fi

if [ -n "$prebuild" ]; then
    step "the background build of the Cortex-M images (its CPU time is counted here)"
    rc=0
    wait "$prebuild" || rc=$?
    prebuild=""
    if [ "$rc" -ne 0 ]; then
        cat "$prebuild_log"
        echo "check: scripts/mcu.sh --build-only FAILED (exit $rc)"
        exit 1
    fi
    tail -n 3 "$prebuild_log"
fi

step "no_std canaries: isoc-core + khepera-protocol without std or an allocator"
# One target folder for both (they are their own workspaces): the second reuses the first's
# dependencies.
cargo build --manifest-path canary/Cargo.toml --target-dir target/canary
cargo build --manifest-path protocol/canary/Cargo.toml --target-dir target/canary

step_end
echo
echo "all checks passed in $SECONDS s"
