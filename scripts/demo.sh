#!/usr/bin/env bash
# demo.sh [--out DIR]: the main job on a fresh machine.  Sets up Blender as a Python module
# (scripts/setup.sh --module: bpy 5.3 in a venv under $PICKBALL_CACHE), then runs scripts/demo.py:
# a sample scene, a few picks through scripts/pick.py, their JSON on stdout.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
. "$here/env.sh"
bash "$here/setup.sh" --module
exec "$PICKBALL_CACHE/venv-5.3/bin/python" "$here/demo.py" "$@"
