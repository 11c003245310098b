#!/usr/bin/env bash
# test.sh [PYTEST ARGS...]: the one test command (.ci/run runs it).
# Sets up the Blender builds (scripts/setup.sh), lints (ruff, ruff.toml), builds the zip
# (scripts/build.sh), then runs pytest on each build in turn, each with a fresh Blender user folder the tests install the zip into:
#   venv-4.2  bpy 4.2 module     venv-5.3  bpy 5.3 module
#   debian    Debian 13's blender 4.3 binary in the chroot, or $BLENDER if set (run directly)
#   ui        the same blender with its full UI under Xvfb, the Pickball tool driven by simulated
#             events (tests/test_ui.py runs tests/ui/drive_tool.py; screenshots in $PICKBALL_TEST_OUT,
#             default /tmp/pickball-ui)
# Arguments go to pytest (`scripts/test.sh -k rays`); "tests" is added unless one names a path.
# With arguments the ui build is left out, unless PICKBALL_UI=1.
# Every build runs even if one fails; exits non-zero if any did.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/env.sh"
repo=$(cd "$here/.." && pwd)
cd "$repo"

now() { local t=$EPOCHREALTIME; echo "${t/,/.}"; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1fs", b - a }'; }

t=$(now)
bash scripts/setup.sh || { echo "test: scripts/setup.sh failed" >&2; exit 1; }
echo "test: setup $(since "$t")"
t=$(now)
# The linter first, with the repository's ruff.toml: a finding fails the run before any test.
"$PICKBALL_CACHE/venv-5.3/bin/ruff" check --no-cache . || { echo "test: ruff found problems (ruff.toml)" >&2; exit 1; }
echo "test: ruff $(since "$t")"
t=$(now)
zip=$(bash scripts/build.sh) || { echo "test: scripts/build.sh failed" >&2; exit 1; }
echo "test: build $(since "$t"): $zip"
export PICKBALL_ZIP=$zip

# Blender's own answers for live viewport regions (perspective, orthographic, camera views with
# zoom and offset) need a real UI: Debian's blender (or $BLENDER) under Xvfb records them once into
# a .blend + .json that the background tests of every build read (tests/ui/make_view_fixtures.py).
t=$(now)
user=
fixtures=$(mktemp -d /tmp/pickball-views-XXXXXX)
trap 'rm -rf "$user" "$fixtures"' EXIT
if bash scripts/xvfb_blender.sh --python tests/ui/make_view_fixtures.py -- "$fixtures/views.blend" \
        >"$fixtures/log.txt" 2>&1; then
    export PICKBALL_VIEWS=$fixtures/views.blend
    echo "test: viewport fixtures $(since "$t"): $PICKBALL_VIEWS"
else
    tail -n 30 "$fixtures/log.txt" >&2
    echo "test: making the viewport fixtures failed (the viewport ray tests will fail)" >&2
fi

args=("$@") has_path=
for a in "$@"; do [ -e "${a%%::*}" ] && has_path=1; done
[ -n "$has_path" ] || args=(tests "$@")

in_blender=(--background --factory-startup --python-exit-code 1 --python tests/run_in_blender.py --)
venv() { env -u PICKBALL_UI PICKBALL_USER_DIR="$user" "$PICKBALL_CACHE/$1/bin/python" -P -m pytest "${args[@]}"; }
debian() {
    scripts/chroot.sh env BLENDER_USER_RESOURCES="$user" PICKBALL_ZIP="$zip" PICKBALL_VIEWS="${PICKBALL_VIEWS:-}" \
        ${PICKBALL_SEED:+PICKBALL_SEED=$PICKBALL_SEED} blender "${in_blender[@]}" "${args[@]}"
}
own_blender() {
    env -u BLENDER_USER_CONFIG -u BLENDER_USER_SCRIPTS -u BLENDER_USER_EXTENSIONS \
        -u BLENDER_USER_DATAFILES -u PICKBALL_UI BLENDER_USER_RESOURCES="$user" \
        "$BLENDER" "${in_blender[@]}" "${args[@]}"
}

ui() {  # one run of the real UI, pytest on the host (venv-5.3's) only starting it: no bpy, no conftest
    env PICKBALL_UI=1 PICKBALL_USER_DIR="$user" PICKBALL_TEST_OUT="$ui_out" \
        "$PICKBALL_CACHE/venv-5.3/bin/python" -P -m pytest --noconftest -p no:cacheprovider -s -q \
        tests/test_ui.py
}
ui_out=${PICKBALL_TEST_OUT:-/tmp/pickball-ui}

summary=() failed=0
run() {  # run NAME CMD...: one build, in a fresh user folder under /tmp (shared with the chroot)
    local name=$1 rc t; shift
    printf '\n===== %s =====\n' "$name"
    user=$(mktemp -d /tmp/pickball-user-XXXXXX)
    t=$(now)
    "$@"; rc=$?
    rm -rf "$user"
    if [ "$rc" -eq 0 ]; then summary+=("PASS  $name  $(since "$t")")
    else summary+=("FAIL  $name  $(since "$t")  (pytest exit $rc)"); failed=1; fi
}

run "venv-4.2: bpy 4.2 module" venv venv-4.2
run "venv-5.3: bpy 5.3 module" venv venv-5.3
if [ -n "${BLENDER:-}" ]; then run "BLENDER=$BLENDER" own_blender
else run "debian: blender 4.3 binary (chroot)" debian; fi
if [ $# -eq 0 ] || [ "${PICKBALL_UI:-}" = 1 ]; then
    run "ui: ${BLENDER:-blender 4.3} under Xvfb, the tool driven by events (screenshots: $ui_out)" ui
else
    summary+=("SKIP  ui (arguments given; PICKBALL_UI=1 runs it too)")
fi

printf '\n===== summary: pytest %s =====\n' "${args[*]}"
printf '%s\n' "${summary[@]}"
exit "$failed"
