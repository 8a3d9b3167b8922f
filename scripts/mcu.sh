#!/usr/bin/env bash
# The planner core on Cortex-M under QEMU (see embedded/README.md).
#
#   bash scripts/mcu.sh [--maps "STEM ..."] [--targets "TRIPLE ..."] [--skip-run "TRIPLE:STEM ..."]
#                       [--jobs N] [--no-budget] [--build-only] [--no-sure-planes]
#
# Installs what it needs when it is missing (Debian packages, as root), builds one bare-metal
# image per target and map (embedded/, RUSTC_BOOTSTRAP=1 cargo build -Zbuild-std=core with
# Debian's rustc in /usr/bin; every target in one cargo call, so the two targets' crates build
# side by side), runs each under qemu-system-arm with -icount shift=0 (--jobs at a time, default
# the number of cores; -icount makes an image's instruction count the same however many run
# beside it) and prints one line per target and map on stdout, in the order of the arguments:
#
#   mcu: <target> <map-file-stem> length_px=<f> waypoints=<n> hash=<hex> flash=<bytes> ram=<bytes> stack=<bytes> instructions=<n>
#
# length_px as `isoc plan` writes stats.length_px (2 decimals; the exact f32 bits are in the
# image's own output), hash the FNV-1a waypoint hash (embedded/src/hash.rs), flash and ram from
# the ELF (text + data, data + bss: every static), stack the painted high-water mark. After
# each, what the plan used of every workspace region and of the waypoint buffer (bytes
# used/size; painted before the plan and read back like the stack, embedded/src/usage.rs):
#
#   mcu-memory: <target> <map-file-stem> FreePlane=<used>/<size> ... Scratch=<used>/<size> Waypoints=<used>/<size>
#
# --skip-run: images built (their stack frames are read) but not run, e.g. the CI's
# `thumbv7m-none-eabi:03_001__640x640` (the longest run, about 100 s; the full set without
# --skip-run is the slow job, see embedded/README.md).
# Then, unless --no-budget, the STM32F405 budget: each map linked against 128 KiB SRAM + 64 KiB
# CCM (stack in the CCM), one line per map:
#
#   mcu-budget: stm32f405 <stem> fits=<yes|no> sram=<bytes>/131072 ccm=<waypoints>+<stack>/65536 [reason=...]
#
# (the workspace in the SRAM; the waypoint buffer and the stack, as measured on the MPS2 run of
# the same image, in the CCM; for a map whose link fails the sizes are the MPS2 image's).
#
# --no-sure-planes: the plan images' workspace without the sure planes (ISOC_MCU_SURE_PLANES=0,
# embedded/build.rs: less RAM, the same plans in about twice the instructions).
# --build-only: the images (plan images, serve, the STM32F405 links) are built and nothing is run
# or printed on stdout; scripts/check.sh starts it in the background while clippy and the host's
# test build run, so that the test's own mcu.sh finds every image built. One mcu.sh at a time:
# another one waits for the lock (embedded/target/mcu/.lock) until the first has finished.
# Everything else (build logs, the images' raw output) goes to stderr and to
# embedded/target/mcu/<target>/<stem>.{mps2.elf,txt}; the M4F's serve image (the firmware with
# the Q extension on UART0, see embedded/README.md) is built as serve.mps2.elf, not run. Exit status 1 when a build, run or plan fails
# (a map that does not fit the STM32F405 is reported, not a failure).
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)

MAPS="02_001__120x222 02_002__288x288 02_003__300x300 03_001__640x640"
TARGETS="thumbv7em-none-eabihf thumbv7m-none-eabi"
BUDGET=1
BUDGET_MAPS="02_001__120x222 02_002__288x288 02_003__300x300 03_001__640x640"
SKIP_RUN=""
BUILD_ONLY=0
JOBS=$(nproc 2>/dev/null || echo 2)
while [ $# -gt 0 ]; do
    case "$1" in
        --maps) MAPS="$2"; BUDGET_MAPS="$2"; shift 2 ;;
        --targets) TARGETS="$2"; shift 2 ;;
        --skip-run) SKIP_RUN="$2"; shift 2 ;;
        --jobs) JOBS="$2"; shift 2 ;;
        --no-budget) BUDGET=0; shift ;;
        --build-only) BUILD_ONLY=1; shift ;;
        --no-sure-planes) export ISOC_MCU_SURE_PLANES=0; shift ;;
        -h|--help) sed -n '2,44p' "$0"; exit 0 ;;
        *) echo "mcu.sh: unknown argument $1 (see --help)" >&2; exit 2 ;;
    esac
done
case "$JOBS" in ''|*[!0-9]*|0) echo "mcu.sh: --jobs wants a whole number from 1, not '$JOBS'" >&2; exit 2 ;; esac
# Seconds one QEMU run may take (03_001 on the M3 is the longest).
RUN_TIMEOUT=${ISOC_MCU_TIMEOUT:-900}

log() { printf 'mcu.sh: %s\n' "$*" >&2; }

# --- set-up: Debian's rustc with the library sources, QEMU, the linker, binutils ------------
bash scripts/mcu-setup.sh >&2

export PATH=/usr/bin:$PATH
export RUSTC_BOOTSTRAP=1
OUT=embedded/target/mcu

# One mcu.sh at a time: two would rebuild each other's images (the memory map is chosen by an
# environment variable) and copy half-built ones.
mkdir -p "$OUT"
exec 9>"$OUT/.lock"
if ! flock -n 9; then
    log "another scripts/mcu.sh is building or running the images: waiting for it"
    flock 9
fi

machine_of() {
    case "$1" in
        thumbv7em-none-eabihf) echo "mps2-an386 cortex-m4" ;;
        thumbv7m-none-eabi) echo "mps2-an385 cortex-m3" ;;
        *) echo "mcu.sh: no QEMU machine for target $1" >&2; exit 2 ;;
    esac
}

# build "TARGET ..." MEMORY IMAGE...: the images (a map stem for its plan image, or `serve`) for
# every target, linked against MEMORY in one cargo build (the crates of both targets build in
# parallel), copied to $OUT/<target>/<image>.<memory>.elf; an image whose link failed has no ELF
# there (cargo's words in $OUT/<target>/build.<memory>.log).
build() {
    local targets=$1 memory=$2 image bin target bins=() tflags=()
    shift 2
    for target in $targets; do
        tflags+=(--target "$target")
        mkdir -p "$OUT/$target"
        for image in "$@"; do
            bin=$image
            [ "$image" = serve ] || bin="plan_$image"
            rm -f "$OUT/$target/$image.$memory.elf" "embedded/target/$target/release/$bin"
        done
    done
    for image in "$@"; do
        bin=$image
        [ "$image" = serve ] || bin="plan_$image"
        bins+=(--bin "$bin")
    done
    # From embedded/: cargo reads embedded/.cargo/config.toml (linker, flags) by the directory
    # it runs in, not by the manifest's. --keep-going: one image that does not fit does not
    # stop the others.
    local log="$OUT/build.$memory.log"
    (cd embedded && ISOC_MCU_MEMORY="$memory" cargo build --quiet --release --keep-going \
        -Zbuild-std=core "${tflags[@]}" "${bins[@]}") >"$log" 2>&1 || true
    for target in $targets; do
        cp "$log" "$OUT/$target/build.$memory.log"
        for image in "$@"; do
            bin=$image
            [ "$image" = serve ] || bin="plan_$image"
            local rel="embedded/target/$target/release/$bin"
            if [ -f "$rel" ]; then cp "$rel" "$OUT/$target/$image.$memory.elf"; fi
        done
    done
}

# run_image TARGET STEM: runs the image under QEMU into $OUT/<target>/<stem>.txt and writes
# QEMU's exit status (124 on a timeout) and the seconds it took to <stem>.rc.
run_image() {
    local target=$1 stem=$2 machine cpu rc=0 t0=$SECONDS
    read -r machine cpu <<<"$(machine_of "$target")"
    timeout "$RUN_TIMEOUT" qemu-system-arm -machine "$machine" -cpu "$cpu" -icount shift=0 \
        -semihosting-config enable=on,target=native -nographic -monitor none -serial null \
        -kernel "$OUT/$target/$stem.mps2.elf" </dev/null >"$OUT/$target/$stem.txt" 2>&1 || rc=$?
    echo "$rc $((SECONDS - t0))" >"$OUT/$target/$stem.rc"
}

# field KEY FILE: the value of the first KEY=value word in FILE.
field() { grep -o "\b$1=[^ ]*" "$2" | head -n1 | cut -d= -f2; }

# size_of ELF: "flash ram" (Berkeley text + data, data + bss).
size_of() { arm-none-eabi-size "$1" | awk 'NR == 2 { print $1 + $2, $2 + $3 }'; }

status=0
declare -A STACK RAM WAYPOINTS
for target in $TARGETS; do machine_of "$target" >/dev/null; done
log "build $TARGETS: $MAPS"
t0=$SECONDS
# shellcheck disable=SC2086
build "$TARGETS" mps2 $MAPS
# the M4F also gets the firmware image that serves the Q extension on its UART (the same
# target directory: only the serve binary is new)
case " $TARGETS " in
    *" thumbv7em-none-eabihf "*)
        build thumbv7em-none-eabihf mps2 serve
        if [ ! -f "$OUT/thumbv7em-none-eabihf/serve.mps2.elf" ]; then
            cat "$OUT/thumbv7em-none-eabihf/build.mps2.log" >&2
            log "FAILED: build thumbv7em-none-eabihf serve"
            status=1
        fi ;;
esac
log "built in $((SECONDS - t0)) s"
if [ "$BUILD_ONLY" -eq 1 ]; then
    for target in $TARGETS; do
        for stem in $MAPS; do
            if [ ! -f "$OUT/$target/$stem.mps2.elf" ]; then
                cat "$OUT/$target/build.mps2.log" >&2
                log "FAILED: build $target $stem"
                status=1
            fi
        done
    done
    if [ "$BUDGET" -eq 1 ]; then
        # shellcheck disable=SC2086
        build thumbv7em-none-eabihf stm32f405 $BUDGET_MAPS
        log "linked against the STM32F405: $BUDGET_MAPS"
    fi
    log "done in $SECONDS s (--build-only)"
    exit $status
fi

# the runs, $JOBS at a time
runs=()
for target in $TARGETS; do
    for stem in $MAPS; do
        case " $SKIP_RUN " in *" $target:$stem "*) log "skip the run of $target $stem (--skip-run)"; continue ;; esac
        rm -f "$OUT/$target/$stem.rc" "$OUT/$target/$stem.txt"
        if [ ! -f "$OUT/$target/$stem.mps2.elf" ]; then
            cat "$OUT/$target/build.mps2.log" >&2
            log "FAILED: build $target $stem"
            status=1
            continue
        fi
        runs+=("$target $stem")
    done
done
# the largest maps first (MAPS lists them smallest first), so that the short runs fill the
# other core beside the long ones
schedule=()
read -r -a stems <<<"$MAPS"
for ((i = ${#stems[@]} - 1; i >= 0; i--)); do
    for r in "${runs[@]}"; do
        [ "${r#* }" = "${stems[i]}" ] && schedule+=("$r")
    done
done
t0=$SECONDS
running=0
for r in "${schedule[@]}"; do
    if [ "$running" -ge "$JOBS" ]; then wait -n || true; running=$((running - 1)); fi
    read -r target stem <<<"$r"
    log "run $target $stem on $(machine_of "$target")"
    run_image "$target" "$stem" &
    running=$((running + 1))
done
wait || true
log "ran ${#runs[@]} images in $((SECONDS - t0)) s, $JOBS at a time"

for r in "${runs[@]}"; do
    read -r target stem <<<"$r"
    elf="$OUT/$target/$stem.mps2.elf"
    txt="$OUT/$target/$stem.txt"
    rc=1 secs=?
    [ -f "$OUT/$target/$stem.rc" ] && read -r rc secs <"$OUT/$target/$stem.rc"
    cat "$txt" >&2 2>/dev/null || true
    log "ran $target $stem in $secs s"
    if [ "$rc" -ne 0 ] || ! grep -q '^plan: ok' "$txt"; then
        log "FAILED: $target $stem (exit $rc$( [ "$rc" -eq 124 ] && echo ", timed out after ${RUN_TIMEOUT}s"))"
        status=1
        continue
    fi
    read -r flash ram <<<"$(size_of "$elf")"
    STACK["$target $stem"]=$(field stack "$txt")
    RAM["$target $stem"]=$ram
    WAYPOINTS["$target $stem"]=$(field waypoint_buffer "$txt")
    echo "mcu: $target $stem length_px=$(field length_px "$txt") waypoints=$(field waypoints "$txt") hash=$(field hash "$txt") flash=$flash ram=$ram stack=$(field stack "$txt") instructions=$(field instructions "$txt")"
    # what the plan used of each workspace region and of the waypoint buffer (bytes used/size,
    # painted and read back like the stack: embedded/src/usage.rs)
    memory=$(grep -m1 '^memory:' "$txt" | cut -d' ' -f2- || true)
    if [ -n "$memory" ]; then echo "mcu-memory: $target $stem $memory"; fi
done

if [ "$BUDGET" -eq 1 ]; then
    target=thumbv7em-none-eabihf
    ram_max=$((128 * 1024))
    ccm=$((64 * 1024))
    log "link against the STM32F405: $BUDGET_MAPS"
    # shellcheck disable=SC2086
    build "$target" stm32f405 $BUDGET_MAPS
    blog="$OUT/$target/build.stm32f405.log"
    for stem in $BUDGET_MAPS; do
        elf="$OUT/$target/$stem.stm32f405.elf"
        stack=${STACK["$target $stem"]:-unmeasured}
        if [ ! -f "$elf" ]; then
            if ! grep -q "will not fit in region" "$blog"; then
                cat "$blog" >&2
                log "FAILED: link $stem against the STM32F405 (not an overflow)"
                status=1
                continue
            fi
            # The same statics as the MPS2 image's: all but the waypoints for the SRAM.
            need=${RAM["$target $stem"]:-0}
            wp=${WAYPOINTS["$target $stem"]:-0}
            echo "mcu-budget: stm32f405 $stem fits=no sram=$((need - wp))/$ram_max ccm=$wp+$stack/$ccm reason=the_statics_do_not_fit_(lld)"
            continue
        fi
        # the SRAM holds .data + .bss, the CCM .ccmbss (the waypoints) and the stack
        sram=$(arm-none-eabi-size -A "$elf" | awk '$1 == ".data" || $1 == ".bss" || $1 == ".uninit" { s += $2 } END { print s + 0 }')
        ccmbss=$(arm-none-eabi-size -A "$elf" | awk '$1 == ".ccmbss" { s += $2 } END { print s + 0 }')
        room=$((ccm - ccmbss))
        fits=yes
        reason=""
        if [ "$stack" = unmeasured ] || [ "$stack" -gt "$room" ]; then
            fits=no
            reason=" reason=stack_${stack}_exceeds_the_${room}_bytes_the_CCM_has_beside_${ccmbss}_bytes_of_waypoints"
        fi
        echo "mcu-budget: stm32f405 $stem fits=$fits sram=$sram/$ram_max ccm=$ccmbss+$stack/$ccm$reason"
    done
fi
log "done in $SECONDS s"
exit $status
