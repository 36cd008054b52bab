#!/usr/bin/env bash
# System packages the build needs: libclang for the `fmi` crate's bindgen, a C compiler
# for the test FMU written in C, and the tests need: headless Chromium for the web pages'
# browser test (tests/test_browser.py), the aarch64 and i686 Linux cross compilers for the
# second-platform builds `pack --add-binaries` merges (orchestrator/tests/pack_platforms.rs,
# tests/test_platforms.py; measured 2026-12-24: 34 s of apt-get update and install with the
# downloads, 20 s from apt's cache). Installs them only when missing (Debian/Ubuntu, as
# root or with sudo).
set -euo pipefail
need=()
# libclang itself (libclang.so, libclang-14.so.1), not libclang-cpp, which some images ship
# without it and which bindgen cannot use.
have_libclang() {
  ldconfig -p 2>/dev/null | grep -qE 'libclang(-[0-9.]+)?\.so' && return 0
  ls /usr/lib/llvm-*/lib/libclang.so* /usr/lib/llvm-*/lib/libclang-[0-9]*.so* >/dev/null 2>&1
}
if command -v dpkg-query >/dev/null 2>&1; then
  # Debian: the -dev package also brings clang's own headers, which bindgen needs.
  dpkg-query -W -f='${Status}' libclang-dev 2>/dev/null | grep -q 'install ok installed' || need+=(libclang-dev)
else
  have_libclang || need+=(libclang-dev)
fi
command -v cc >/dev/null 2>&1 || need+=(gcc)
command -v aarch64-linux-gnu-gcc >/dev/null 2>&1 || need+=(gcc-aarch64-linux-gnu)
command -v i686-linux-gnu-gcc >/dev/null 2>&1 || need+=(gcc-i686-linux-gnu)
command -v python3 >/dev/null 2>&1 || need+=(python3 python3-venv)
# Debian's package is `chromium` (Ubuntu's is a snap wrapper: install it by hand there).
command -v chromium >/dev/null 2>&1 || command -v chromium-browser >/dev/null 2>&1 || need+=(chromium)
if [ ${#need[@]} -gt 0 ]; then
  echo "installing system packages: ${need[*]}" >&2
  SUDO=""
  [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi
