#!/usr/bin/env bash
# Set up every Blender build Pickball is tested on, in a cache folder outside the checkout:
#   venv-4.2   Python 3.11 + bpy 4.2 LTS from PyPI   (Blender as a Python module, oldest supported line)
#   venv-5.3   Python 3.13 + bpy 5.3 from PyPI       (the newest release Python 3.13 takes)
#   trixie/    a Debian 13 root with its blender 4.3 binary (a real Blender, run with chroot)
# Idempotent: what exists is reused.  PICKBALL_CACHE moves the cache; BLENDER=/path/to/blender
# makes the tests use your own Blender binary instead of the Debian root (then no root is made).
#   setup.sh            everything the tests need
#   setup.sh --module   only venv-4.2 (Blender as a Python module, 4.2 LTS): what scripts/demo.py
#                       needs (the oldest supported Blender, so the demo.blend it saves opens in every
#                       supported Blender: a file saved by 5.x does not open in 4.x)
set -euo pipefail
only_module=
case "${1:-}" in
    --module) only_module=1 ;;
    "") ;;
    *) echo "setup: unknown option: $1 (use --module or nothing)" >&2; exit 2 ;;
esac
here=$(cd "$(dirname "$0")" && pwd)
. "$here/env.sh"

log() { printf 'setup: %s\n' "$*" >&2; }

# Noisy steps (pip, pyenv, debootstrap, apt-get) write to this log; on failure its tail is shown.
logfile="$PICKBALL_CACHE/setup.log"
quiet() {  # quiet CMD...: run CMD with its output in $logfile
    printf '\n== %s: %s\n' "$(date '+%F %T')" "$*" >>"$logfile"
    "$@" >>"$logfile" 2>&1 && return 0
    local rc=$?
    log "failed ($rc): $*; last lines of $logfile:"
    tail -n 25 "$logfile" >&2
    exit "$rc"
}

find_python() {  # find_python 3.13 [installed] -> path of a python3.13 interpreter, or nothing
    local v=$1 p
    for p in "$(command -v "python$v" 2>/dev/null || true)" \
             "${PYENV_ROOT:-$HOME/.pyenv}"/versions/"$v"*/bin/"python$v"; do
        # The real interpreter, not a pyenv shim (a venv made from a shim breaks when pyenv changes).
        if [ -n "$p" ] && [ -x "$p" ] && p=$("$p" -c 'import sys; print(sys.executable)' 2>/dev/null) \
                && [ -n "$p" ]; then
            echo "$p"; return 0
        fi
    done
    if [ -z "${2:-}" ] && command -v pyenv >/dev/null 2>&1; then
        log "installing Python $v with pyenv"
        quiet pyenv install -s "$v"
        find_python "$v" installed; return $?
    fi
    return 1
}

make_venv() {  # make_venv NAME PYVER REQUIREMENTS...
    local name=$1 pyver=$2; shift 2
    local dir="$PICKBALL_CACHE/$name" stamp py
    stamp=$(printf '%s\n' "$@" | sha1sum | cut -c1-12)
    if [ -f "$dir/.stamp-$stamp" ]; then return 0; fi
    if [ -x "$dir/bin/python" ] && "$dir/bin/python" -c 'import bpy' >/dev/null 2>&1; then
        # a working venv with other pins: install what changed (pip keeps what is satisfied)
        log "updating $name: $*"
    else
        py=$(find_python "$pyver") || { log "no Python $pyver found (install it, e.g. with pyenv)"; exit 1; }
        log "making $name with $py: $*"
        rm -rf "$dir"
        "$py" -m venv "$dir"
        quiet "$dir/bin/python" -m pip install --upgrade pip
    fi
    rm -f "$dir"/.stamp-*
    quiet "$dir/bin/python" -m pip install "$@"
    "$dir/bin/python" -c 'import bpy, numpy; print("setup:", bpy.app.version_string, "numpy", numpy.__version__)' >&2
    touch "$dir/.stamp-$stamp"
}

mkdir -p "$PICKBALL_CACHE"
# numpy pinned to what each Blender release bundles (4.2 LTS: 1.26.4; 5.3 wheel asks numpy>=2.2,<3).
# ruff (the linter scripts/test.sh runs first, with the repository's ruff.toml) in both.
make_venv venv-4.2 3.11 bpy==4.2.23 numpy==1.26.4 pytest==8.3.5 hypothesis==6.131.0 ruff==0.17.7
[ -z "$only_module" ] || exit 0
make_venv venv-5.3 3.13 bpy==5.3.0 numpy==2.3.5 pytest==8.3.5 hypothesis==6.131.0 ruff==0.17.7

if [ -n "${BLENDER:-}" ]; then
    log "BLENDER=$BLENDER given: no Debian root needed"
    exit 0
fi

# A Debian 13 root for Debian's blender binary (Debian 12's blender 3.4 has no extensions).
root="$PICKBALL_CACHE/trixie"
pkgs="blender python3-numpy python3-pytest python3-hypothesis xvfb xauth libgl1-mesa-dri x11-apps imagemagick"
if [ ! -f "$root/.stamp-$(echo "$pkgs" | sha1sum | cut -c1-12)" ]; then
    command -v debootstrap >/dev/null 2>&1 || { log "installing debootstrap"; quiet apt-get update; quiet apt-get install -y debootstrap; }
    if [ ! -x "$root/usr/bin/apt-get" ]; then
        # Use the mirror this machine's apt already uses, if it names one.
        mirror=$(grep -hoE '^(URIs:|deb) +[^ ]+/debian/?( |$)' /etc/apt/sources.list /etc/apt/sources.list.d/*.sources 2>/dev/null \
                 | head -n1 | awk '{print $2}' || true)
        log "debootstrap trixie into $root ${mirror:+from $mirror}"
        rm -rf "$root"
        quiet debootstrap --variant=minbase trixie "$root" $mirror
    fi
    log "installing into the Debian root: $pkgs"
    quiet "$here/chroot.sh" sh -c "apt-get update && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends $pkgs"
    touch "$root/.stamp-$(echo "$pkgs" | sha1sum | cut -c1-12)"
fi
"$here/chroot.sh" blender --version 2>/dev/null | head -n1 | sed 's/^/setup: debian /' >&2
