#!/usr/bin/env bash
# Installs what the build and the test suite need and are missing, on a Debian machine with Rust.
# Idempotent: a second run installs nothing. Run it (`bash tests/setup.sh [--rust-only] [--windows]`)
# or source it; sourcing leaves the caller's shell options alone and exports PAM_VENV.
#   --rust-only   system packages only (what `cargo build` needs), no Python venv
#   --windows     also the toolchain of the win64 binaries and Wine to run them (PAM_WINDOWS_PACKAGES)
# Only apt and PyPI are needed from the network.

# System packages, one list for the whole project:
#   libclang-dev  bindgen, for fmi-sys
#   liblapack-dev libblas-dev
#                 Debian's reference LAPACK and BLAS, linked statically into the FMUs for
#                 clarabel's SDP solver (.cargo/config.toml), in place of netlib-src's sources
#   gfortran      the static Fortran runtime of that LAPACK (fmu/control/build.rs)
#   cmake         builds the LAPACK sources of the win64 binaries (with --windows)
#   binutils      readelf, to check what the packed .so files link against
#   valgrind      the memcheck step of the test command (tests/valgrind.sh)
PAM_APT_PACKAGES=(libclang-dev liblapack-dev libblas-dev gfortran cmake binutils valgrind)
# The win64 binaries (fmu/pack/src/win64.rs) and the Wine step of the test command (tests/wine.sh):
#   rustc-web cargo-web rust-web-src  Debian's Rust 1.96 with its standard library's sources, for
#                                     -Zbuild-std (installs /usr/bin/cargo and /usr/bin/rustc;
#                                     rustup's come first on PATH and stay the default)
#   gcc-mingw-w64-x86-64              the MinGW-w64 C compiler and linker
#   gfortran-mingw-w64-x86-64         the Fortran compiler for the LAPACK sources
#   wine64                            runs pamsim.exe and the conformance tests on the win64 binaries
PAM_WINDOWS_PACKAGES=(rustc-web cargo-web rust-web-src gcc-mingw-w64-x86-64 gfortran-mingw-w64-x86-64 wine64)

PAM_REPO="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
export PAM_VENV="$PAM_REPO/.venv"

pam_setup() (
    set -euo pipefail
    local rust_only=0 windows=0
    for arg in "$@"; do
        case "$arg" in
            --rust-only) rust_only=1 ;;
            --windows) windows=1 ;;
            *) echo "setup: unknown option '$arg' (known: --rust-only, --windows)" >&2; return 2 ;;
        esac
    done

    local wanted=("${PAM_APT_PACKAGES[@]}")
    [ "$windows" = 0 ] || wanted+=("${PAM_WINDOWS_PACKAGES[@]}")
    if [ "$rust_only" = 0 ]; then
        # Debian splits venv/ensurepip out of python3; a python3 that has them needs nothing.
        if ! command -v python3 >/dev/null; then
            wanted+=(python3 python3-venv)
        elif ! python3 -c 'import ensurepip, venv' 2>/dev/null; then
            wanted+=(python3-venv)
        fi
    fi

    local missing=() pkg
    for pkg in "${wanted[@]}"; do
        if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q 'install ok installed'; then
            missing+=("$pkg")
        fi
    done
    if [ "${#missing[@]}" -gt 0 ]; then
        local sudo=()
        [ "$(id -u)" -eq 0 ] || sudo=(sudo)
        echo "setup: installing system packages: ${missing[*]}"
        "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive apt-get update -q
        "${sudo[@]}" env DEBIAN_FRONTEND=noninteractive \
            apt-get install -y -q --no-install-recommends "${missing[@]}"
    else
        echo "setup: system packages present: ${wanted[*]}"
    fi

    command -v cargo >/dev/null || { echo "setup: cargo not found; install Rust (rustup) first" >&2; return 1; }
    cargo clippy --version >/dev/null 2>&1 || { echo "setup: cargo clippy not found (rustup component add clippy)" >&2; return 1; }
    cargo fmt --version >/dev/null 2>&1 || { echo "setup: cargo fmt not found (rustup component add rustfmt)" >&2; return 1; }

    [ "$rust_only" = 1 ] && return 0

    local requirements="$PAM_REPO/tests/requirements.txt"
    local stamp="$PAM_VENV/.requirements.sha256"
    local want_hash
    want_hash="$(sha256sum "$requirements" | cut -d' ' -f1)"
    if [ ! -x "$PAM_VENV/bin/python" ]; then
        echo "setup: creating the Python venv $PAM_VENV"
        python3 -m venv "$PAM_VENV"
    fi
    if [ ! -f "$stamp" ] || [ "$(cat "$stamp")" != "$want_hash" ]; then
        echo "setup: installing tests/requirements.txt into the venv"
        "$PAM_VENV/bin/python" -m pip install -q --disable-pip-version-check --no-input -r "$requirements"
        "$PAM_VENV/bin/python" -m pip check --disable-pip-version-check
        echo "$want_hash" > "$stamp"
    else
        echo "setup: venv up to date ($PAM_VENV)"
    fi
)

if [ "${BASH_SOURCE[0]}" = "$0" ]; then
    pam_setup "$@"
else
    pam_setup "$@" || return $?
fi
