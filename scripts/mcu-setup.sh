#!/usr/bin/env bash
# Installs what the Cortex-M images need when it is missing (idempotent: installed packages are
# left alone, nothing is fetched when all are there). Debian 12's packages:
# - rustc-web, cargo-web, rust-web-src (bookworm-security): rustc/cargo 1.96 in /usr/bin with the
#   library sources -Zbuild-std compiles `core` from (rustup's toolchain has no thumb targets);
# - lld (ld.lld: Debian's rustc has no rust-lld), binutils-arm-none-eabi (size, readelf),
#   qemu-system-arm (the MPS2 AN385/AN386 boards).
# Needs root (CI runs as root) and the Debian package registry.
set -euo pipefail

RUST_PKGS="rustc-web cargo-web rust-web-src"
TOOL_PKGS="lld binutils-arm-none-eabi qemu-system-arm"

missing() {
    local p out=""
    for p in "$@"; do
        if [ "$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null)" != "install ok installed" ]; then
            out="$out $p"
        fi
    done
    echo "$out"
}

need_rust=$(missing $RUST_PKGS)
need_tools=$(missing $TOOL_PKGS)
if [ -z "$need_rust$need_tools" ]; then
    echo "mcu-setup: Debian packages present ($RUST_PKGS $TOOL_PKGS)"
    exit 0
fi
echo "mcu-setup: installing$need_rust$need_tools"
if [ "$(id -u)" -ne 0 ]; then
    echo "mcu-setup: not root: install them with" >&2
    echo "  apt-get update && apt-get install -y -t bookworm-security $RUST_PKGS && apt-get install -y $TOOL_PKGS" >&2
    exit 1
fi
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
if [ -n "$need_rust" ]; then
    apt-get install -y -qq -t bookworm-security $need_rust
fi
if [ -n "$need_tools" ]; then
    apt-get install -y -qq --no-install-recommends $need_tools
fi
echo "mcu-setup: installed$need_rust$need_tools"
