#!/usr/bin/env bash
# xvfb_blender.sh ARGS...: run Blender with its full UI on a private, headless Xvfb display
# (1600x1000x24, software GL through Mesa llvmpipe), as
#     blender --factory-startup --enable-event-simulate --python-exit-code 1 ARGS...
# and exit with Blender's exit code.  Blender is Debian's, run inside the Debian root with
# chroot.sh, or $BLENDER when that is set (then run directly).  Xvfb is the host's when $BLENDER is
# set and the host has one, else the Debian root's (its socket lands in the /tmp both share).
# Xvfb picks a free display itself (-displayfd) and is killed when this script ends, however it ends.
# PICKBALL_XVFB_TIMEOUT (seconds, default 600) bounds Blender's run.  BLENDER_USER_RESOURCES, if set,
# reaches Blender in the chroot too.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)

if [ -n "${BLENDER:-}" ]; then
    run=()
    blender=$BLENDER
    if command -v Xvfb >/dev/null 2>&1; then xvfb=(Xvfb); else xvfb=("$here/chroot.sh" Xvfb); fi
else
    # chroot.sh clears the environment: pass on the user folder (tests install Pickball there).
    run=("$here/chroot.sh" env ${BLENDER_USER_RESOURCES:+"BLENDER_USER_RESOURCES=$BLENDER_USER_RESOURCES"})
    blender=blender
    xvfb=("$here/chroot.sh" Xvfb)
fi

tmp=$(mktemp -d /tmp/pickball-xvfb.XXXXXX)
xpid= bpid=
cleanup() {
    # Blender first (timeout passes the TERM on to it), then Xvfb.
    if [ -n "$bpid" ] && kill -0 "$bpid" 2>/dev/null; then
        kill "$bpid" 2>/dev/null || true
        for _ in $(seq 100); do kill -0 "$bpid" 2>/dev/null || break; sleep 0.1; done
    fi
    if [ -n "$xpid" ] && kill -0 "$xpid" 2>/dev/null; then
        kill "$xpid" 2>/dev/null || true
        for _ in $(seq 50); do kill -0 "$xpid" 2>/dev/null || break; sleep 0.1; done
        kill -9 "$xpid" 2>/dev/null || true
    fi
    wait 2>/dev/null || true
    rm -rf "$tmp"
}
trap cleanup EXIT
trap 'exit 130' INT
trap 'exit 143' TERM

# Xvfb writes the display number it took to fd 3 once it accepts connections.
: >"$tmp/display"
"${xvfb[@]}" -displayfd 3 -screen 0 1600x1000x24 -nolisten tcp -noreset \
    3>"$tmp/display" >"$tmp/xvfb.log" 2>&1 </dev/null &
xpid=$!
display=
for _ in $(seq 200); do
    display=$(tr -dc 0-9 <"$tmp/display")
    [ -n "$display" ] && break
    kill -0 "$xpid" 2>/dev/null || break
    sleep 0.05
done
if [ -z "$display" ]; then
    echo "xvfb_blender.sh: Xvfb did not start; its log:" >&2
    cat "$tmp/xvfb.log" >&2
    exit 2
fi
export DISPLAY=":$display"

# In the background and waited for, so that a signal to this script is acted on at once.
timeout --kill-after=10 "${PICKBALL_XVFB_TIMEOUT:-600}" \
    "${run[@]}" "$blender" --factory-startup --enable-event-simulate --python-exit-code 1 "$@" </dev/null &
bpid=$!
rc=0
wait "$bpid" || rc=$?
bpid=
if [ "$rc" = 124 ]; then echo "xvfb_blender.sh: Blender timed out after ${PICKBALL_XVFB_TIMEOUT:-600}s" >&2; fi
exit "$rc"
