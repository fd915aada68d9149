#!/usr/bin/env bash
# One-step set-up on a fresh Debian machine: system packages, a local venv, the project.
#
#   bash scripts/setup.sh         the runtime dependencies (what the commands need)
#   bash scripts/setup.sh --dev   and the dev extras (pytest, pytest-xdist, ruff, pinocchio,
#                                 pink, daqp)
#
# Then it warms the numba kernel cache (python -m cli.warmup), so that the first
# command compiles nothing. Idempotent: a second run installs and compiles nothing
# unless pyproject.toml, the library's code or the machine changed.
set -euo pipefail
cd "$(dirname "$0")/.."

extras=""
for arg in "$@"; do
    case "$arg" in
        --dev) extras="dev" ;;
        -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
        *) echo "setup: unknown option: $arg (use --dev)" >&2; exit 2 ;;
    esac
done

py=python3.11
command -v "$py" >/dev/null 2>&1 || py=python3

# System libraries the wheels need: open3d links libusb-1.0 and libgomp. python -m venv
# needs ensurepip, which Debian ships apart (python3-venv, python3.X-venv).
installed() { dpkg-query -W -f='${Status}' "$1" 2>/dev/null | grep -q "install ok installed"; }
missing=()
for pkg in libusb-1.0-0 libgomp1; do
    installed "$pkg" || missing+=("$pkg")
done
need_venv=""
"$py" -m ensurepip --version >/dev/null 2>&1 || need_venv=1
if [ -n "$need_venv" ]; then
    installed python3-venv || missing+=(python3-venv)
    ver=$("$py" -c 'import sys; print("%d.%d" % sys.version_info[:2])')
    # the versioned package too, when apt knows it (python3-venv pulls in the default
    # python3's only: 3.11 on Debian 12)
    if ! installed "python$ver-venv" && apt-cache show "python$ver-venv" >/dev/null 2>&1; then
        missing+=("python$ver-venv")
    fi
fi
if [ ${#missing[@]} -gt 0 ]; then
    sudo=""
    [ "$(id -u)" -eq 0 ] || sudo="sudo"
    echo "setup: installing system packages: ${missing[*]}" >&2
    $sudo apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# A venv made without ensurepip has no pip and stays broken: make it again.
if ! .venv/bin/python -m pip --version >/dev/null 2>&1; then
    [ ! -e .venv ] || echo "setup: .venv has no working pip: creating it again" >&2
    rm -rf .venv
    "$py" -m venv .venv
fi
pip=(.venv/bin/python -m pip -q --disable-pip-version-check)

# The install stamp: pyproject.toml's hash, then "dev" once the dev extras are in.
stamp=.venv/.hri-installed
want=$(sha256sum pyproject.toml | cut -d' ' -f1)
{ read -r have have_extras < "$stamp"; } 2>/dev/null || { have=""; have_extras=""; }
if [ "$have" != "$want" ] || { [ "$extras" = "dev" ] && [ "$have_extras" != "dev" ]; }; then
    # A dev install stays one: the runtime set-up never removes the dev extras.
    [ "$have" = "$want" ] || [ "$have_extras" != "dev" ] || extras="dev"
    # The distribution was called "hri" before (a name taken on PyPI): remove that install.
    if "${pip[@]}" show hri 2>/dev/null | grep -qx "Editable project location: $PWD"; then
        "${pip[@]}" uninstall -y hri
    fi
    echo "setup: installing hri-tools${extras:+ [$extras]} and its dependencies into .venv" >&2
    "${pip[@]}" install -e ".${extras:+[$extras]}"
    echo "$want ${extras}" > "$stamp"
fi

# Bytecode of the project's own modules (pip compiles the dependencies'): every command
# then reads it instead of compiling ~130 modules from source, 0.2-0.4 s a process, even
# where PYTHONDONTWRITEBYTECODE keeps Python from writing it. Quiet, and only files
# whose bytecode is stale are compiled again.
.venv/bin/python -m compileall -q -j 0 hri_tools cli >/dev/null

# The kernel cache stamp. numba keys a cached kernel on its source file's mtime and
# size, so the stamp holds those (not the contents: a checkout that rewrites a file
# unchanged still invalidates numba's cache), with numba's version, the CPU and the
# cache folder. The warm-up also runs when the cache was cleared (no index file left).
cache=${NUMBA_CACHE_DIR:-hri_tools}
warm=.venv/.hri-kernels
want_warm=$( { find hri_tools -name '*.py' -printf '%p %T@ %s\n' | LC_ALL=C sort;
               .venv/bin/python -c 'import importlib.metadata as m; print(m.version("numba"))';
               grep -m1 'model name' /proc/cpuinfo || true; echo "$cache"; } \
             | sha256sum | cut -d' ' -f1)
if [ "$(cat "$warm" 2>/dev/null)" != "$want_warm" ] \
        || [ -z "$(find "$cache" -name '*.nbi' -print -quit 2>/dev/null)" ]; then
    echo "setup: compiling kernels for this machine (once, 2 to 3 minutes on 2 idle cores)" >&2
    .venv/bin/python -m cli.warmup
    echo "$want_warm" > "$warm"
fi
