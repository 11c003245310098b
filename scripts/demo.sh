#!/usr/bin/env bash
# demo.sh [ARGS...]: the same as `python3 scripts/demo.py [ARGS...]`, the README's main command
# (which sets up Blender as a Python module itself when the Python running it has none).
set -euo pipefail
exec python3 "$(cd "$(dirname "$0")" && pwd)/demo.py" "$@"
