# SPDX-License-Identifier: GPL-3.0-or-later
"""Run pytest inside a real Blender binary and exit with pytest's code.

    BLENDER_USER_RESOURCES=$(mktemp -d) blender --background --factory-startup \
        --python-exit-code 1 --python tests/run_in_blender.py -- [pytest args]

The empty user folder is required (see conftest.py): the tests install Pickball into it.
"""

import sys

import pytest

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
code = int(pytest.main(args))
sys.stdout.flush()
sys.stderr.flush()
if code != 0:  # every failure, including 5 (no tests collected), makes Blender exit non-zero
    sys.exit(code)
