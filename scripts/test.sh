#!/usr/bin/env bash
# test.sh [--quick] [PYTEST ARGS...]: the one test command (.ci/run runs it, with no arguments).
# Sets up the Blender builds (scripts/setup.sh), lints (ruff, ruff.toml), builds the zip
# (scripts/build.sh), makes (or finds cached) the viewport fixtures, then runs pytest on every
# build, each with a fresh Blender user folder the tests install the zip into:
#   venv-4.2  bpy 4.2 module     venv-5.3  bpy 5.3 module
#   debian    Debian 13's blender 4.3 binary in the chroot, or $BLENDER if set (run directly)
#   ui        the same blender with its full UI under Xvfb, the Pickball tool driven by simulated
#             events (tests/test_ui.py runs tests/ui/drive_tool.py; screenshots in $PICKBALL_TEST_OUT,
#             default /tmp/pickball-ui)
# The builds run side by side, $PICKBALL_JOBS at a time (default: the number of cores), each split
# into $PICKBALL_SHARDS (default 2) groups of test files of about equal time (tests/durations.json,
# conftest.shards): every test runs once on every build, the ui run once.  Each job's output is
# printed whole when it ends; then each phase's time and a summary.
#   --quick   ruff and the bpy 5.3 build's tests only (no 4.2, no binary, no UI): for day-to-day work
# Arguments go to pytest (`scripts/test.sh -k rays`); "tests" is added unless one names a path.
# With arguments the builds are not split and the ui build is left out, unless PICKBALL_UI=1.
# Every job runs even if one fails; exits non-zero if any did.
set -uo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/env.sh"
repo=$(cd "$here/.." && pwd)
cd "$repo"

quick=
if [ "${1:-}" = --quick ]; then quick=1; shift; fi

now() { local t=$EPOCHREALTIME; echo "${t/,/.}"; }
since() { awk -v a="$1" -v b="$(now)" 'BEGIN { printf "%.1fs", b - a }'; }
phases=()
phase() { phases+=("$1 $(since "$2")"); echo "test: $1 $(since "$2")${3:+: $3}"; }
start=$(now)

t=$(now)
bash scripts/setup.sh || { echo "test: scripts/setup.sh failed" >&2; exit 1; }
phase setup "$t"
t=$(now)
# The linter first, with the repository's ruff.toml: a finding fails the run before any test.
"$PICKBALL_CACHE/venv-5.3/bin/ruff" check --no-cache . || { echo "test: ruff found problems (ruff.toml)" >&2; exit 1; }
phase ruff "$t"
t=$(now)
zip=$(bash scripts/build.sh) || { echo "test: scripts/build.sh failed" >&2; exit 1; }
phase build "$t" "$zip"
export PICKBALL_ZIP=$zip

# Blender's own answers for live viewport regions (perspective, orthographic, camera views with
# zoom and offset) need a real UI: Debian's blender (or $BLENDER) under Xvfb records them into a
# .blend + .json that the background tests of every build read (tests/ui/make_view_fixtures.py).
# They are Blender's answers, not Pickball's: kept under /tmp (which the Debian root shares), keyed
# by the scripts that make them and the Blender that answered, and made again when either changes.
t=$(now)
if [ -n "${BLENDER:-}" ]; then answered=$("$BLENDER" --version 2>/dev/null | head -n 1)
else answered=$(scripts/chroot.sh dpkg-query -W blender 2>/dev/null); fi
key=$( { cat tests/ui/make_view_fixtures.py tests/ui/uiloop.py scripts/xvfb_blender.sh; echo "$answered"; } \
       | sha1sum | cut -c1-16)
fixtures=${PICKBALL_VIEWS_CACHE:-/tmp/pickball-views-cache}/$key
if [ -f "$fixtures/complete" ]; then
    export PICKBALL_VIEWS=$fixtures/views.blend
    phase "viewport fixtures (cached)" "$t" "$PICKBALL_VIEWS"
else
    rm -rf "$fixtures" && mkdir -p "$fixtures"
    if bash scripts/xvfb_blender.sh --python tests/ui/make_view_fixtures.py -- "$fixtures/views.blend" \
            >"$fixtures/log.txt" 2>&1; then
        touch "$fixtures/complete"
        export PICKBALL_VIEWS=$fixtures/views.blend
        phase "viewport fixtures" "$t" "$PICKBALL_VIEWS"
    else
        tail -n 30 "$fixtures/log.txt" >&2
        echo "test: making the viewport fixtures failed (the viewport ray tests will fail)" >&2
    fi
fi

args=("$@") has_path=
for a in "$@"; do [ -e "${a%%::*}" ] && has_path=1; done
[ -n "$has_path" ] || args=(tests "$@")
pytest_args=(-p no:cacheprovider "${args[@]}")

in_blender=(--background --factory-startup --python-exit-code 1 --python tests/run_in_blender.py --)
# Each job: $1 its folder under /tmp (shared with the chroot): user/ (Blender's user folder),
# tmp/ (pytest's); $2 its shard (K/N) or nothing.
venv() {  # venv DIR SHARD NAME
    env -u PICKBALL_UI PICKBALL_USER_DIR="$1/user" ${2:+PICKBALL_SHARD=$2} \
        "$PICKBALL_CACHE/$3/bin/python" -P -m pytest --basetemp="$1/tmp" "${pytest_args[@]}"
}
debian() {
    scripts/chroot.sh env BLENDER_USER_RESOURCES="$1/user" PICKBALL_ZIP="$zip" PICKBALL_VIEWS="${PICKBALL_VIEWS:-}" \
        ${2:+PICKBALL_SHARD=$2} ${PICKBALL_SEED:+PICKBALL_SEED=$PICKBALL_SEED} \
        blender "${in_blender[@]}" --basetemp="$1/tmp" "${pytest_args[@]}"
}
own_blender() {
    env -u BLENDER_USER_CONFIG -u BLENDER_USER_SCRIPTS -u BLENDER_USER_EXTENSIONS \
        -u BLENDER_USER_DATAFILES -u PICKBALL_UI BLENDER_USER_RESOURCES="$1/user" ${2:+PICKBALL_SHARD=$2} \
        "$BLENDER" "${in_blender[@]}" --basetemp="$1/tmp" "${pytest_args[@]}"
}
ui_out=${PICKBALL_TEST_OUT:-/tmp/pickball-ui}
ui() {  # one run of the real UI, pytest on the host (venv-5.3's) only starting it: no bpy, no conftest
    env PICKBALL_UI=1 PICKBALL_USER_DIR="$1/user" PICKBALL_TEST_OUT="$ui_out" \
        "$PICKBALL_CACHE/venv-5.3/bin/python" -P -m pytest --noconftest -p no:cacheprovider -s -q \
        --basetemp="$1/tmp" tests/test_ui.py
}

# The jobs, longest first (they start in this order as cores free up): a name and a line of words,
# a function and its arguments, each run as FUNCTION DIR ARGS... (the shard last: K/N, or - for none).
names=() cmds=()
job() { names+=("$1"); cmds+=("$2"); }
shards=${PICKBALL_SHARDS:-2}
[ $# -eq 0 ] || shards=1
split() {  # split NAME WORDS: the build as $shards jobs
    local k
    if [ "$shards" -le 1 ]; then job "$1" "$2 -"; return; fi
    for k in $(seq 1 "$shards"); do job "$1 [shard $k/$shards]" "$2 $k/$shards"; done
}
venv_job() { venv "$1" "${3#-}" "$2"; }
debian_job() { debian "$1" "${2#-}"; }
own_blender_job() { own_blender "$1" "${2#-}"; }
skipped=()
if [ -z "$quick" ] && { [ $# -eq 0 ] || [ "${PICKBALL_UI:-}" = 1 ]; }; then
    job "ui: ${BLENDER:-blender 4.3} under Xvfb, the tool driven by events (screenshots: $ui_out)" ui
elif [ -z "$quick" ]; then
    skipped+=("SKIP  ui (arguments given; PICKBALL_UI=1 runs it too)")
fi
if [ -n "$quick" ]; then
    split "venv-5.3: bpy 5.3 module" "venv_job venv-5.3"
    skipped+=("SKIP  venv-4.2, the binary and ui (--quick)")
else
    if [ -n "${BLENDER:-}" ]; then split "BLENDER=$BLENDER" own_blender_job
    else split "debian: blender 4.3 binary (chroot)" debian_job; fi
    split "venv-5.3: bpy 5.3 module" "venv_job venv-5.3"
    split "venv-4.2: bpy 4.2 module" "venv_job venv-4.2"
fi

logs=$(mktemp -d /tmp/pickball-test-logs-XXXXXX)
trap 'rm -rf "$logs"' EXIT
declare -A job_of started
summary=() failed=0 passed_n=0 failed_n=0 skipped_n=0
count() { grep -oE "[0-9]+ ($1)" | awk '{ n += $1 } END { print n + 0 }'; }
finish() {  # finish PID RC: print the job's output whole, then its line in the summary
    local pid=$1 rc=$2 i=${job_of[$1]} took counts
    took=$(since "${started[$1]}")
    printf '\n===== %s: %s in %s =====\n' "${names[$i]}" "$([ "$rc" -eq 0 ] && echo PASS || echo "FAIL (exit $rc)")" "$took"
    cat "$logs/$i.log"
    rm -rf "$logs/$i"
    counts=$(grep -aE '^(=+ )?[0-9]+ (passed|failed|skipped|errors?|deselected)' "$logs/$i.log" | tail -n 1)
    passed_n=$((passed_n + $(count passed <<<"$counts")))
    failed_n=$((failed_n + $(count 'failed|errors?' <<<"$counts")))
    skipped_n=$((skipped_n + $(count skipped <<<"$counts")))
    if [ "$rc" -eq 0 ]; then summary+=("PASS  ${names[$i]}  $took")
    else summary+=("FAIL  ${names[$i]}  $took  (exit $rc)"); failed=1
        [ -n "$counts" ] || failed_n=$((failed_n + 1)); fi
}
t=$(now)
running=0
for i in "${!names[@]}"; do
    while [ "$running" -ge "${PICKBALL_JOBS:-$(nproc)}" ]; do
        wait -n -p pid; rc=$?; finish "$pid" "$rc"; running=$((running - 1))
    done
    mkdir -p "$logs/$i/user" "$logs/$i/tmp"
    read -ra words <<<"${cmds[$i]}"
    ( "${words[0]}" "$logs/$i" "${words[@]:1}" ) >"$logs/$i.log" 2>&1 < /dev/null &
    job_of[$!]=$i started[$!]=$(now) running=$((running + 1))
    echo "test: started ${names[$i]}"
done
while [ "$running" -gt 0 ]; do wait -n -p pid; rc=$?; finish "$pid" "$rc"; running=$((running - 1)); done
phase "tests (${#names[@]} jobs, ${PICKBALL_JOBS:-$(nproc)} at a time)" "$t"

printf '\n===== summary: pytest %s =====\n' "${args[*]}"
printf '%s\n' "${summary[@]}" ${skipped[@]+"${skipped[@]}"}
printf 'phases: %s\n' "$(IFS=,; echo "${phases[*]}" | sed 's/,/, /g'), whole run $(since "$start")"
echo "tests: $passed_n passed, $failed_n failed, $skipped_n skipped"
exit "$failed"
