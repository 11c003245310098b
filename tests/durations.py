# SPDX-License-Identifier: GPL-3.0-or-later
"""tests/durations.json from pytest's ``--durations=0`` output: seconds per test file (setup,
call and teardown added up), which ``conftest.shards`` balances the shards of a build by.

    PICKBALL_SHARDS=1 bash scripts/test.sh --durations=0 ... > log; python3 tests/durations.py log

Only the balance depends on it: a file it does not list counts as the median, and a stale table
makes shards of unequal time, never a test left out."""

import json
import re
import sys
from collections import defaultdict
from pathlib import Path

LINE = re.compile(r"^([0-9.]+)s (?:setup|call|teardown)\s+tests/(test_\w+\.py)::")


def seconds(lines):
    total = defaultdict(float)
    for line in lines:
        m = LINE.match(line)
        if m:
            total[m.group(2)] += float(m.group(1))
    return dict(sorted((k, round(v, 1)) for k, v in total.items()))


if __name__ == "__main__":
    runs = [seconds(Path(p).read_text(errors="replace").splitlines()) for p in sys.argv[1:]]
    merged = {name: max(run.get(name, 0.0) for run in runs) for run in runs for name in run}
    out = Path(__file__).with_name("durations.json")
    out.write_text(json.dumps({"about": "seconds per test file, the slowest of the runs given "
                               "(tests/durations.py); conftest.shards balances shards by them",
                               "seconds": dict(sorted(merged.items()))}, indent=1) + "\n")
    print(f"{out}: {len(merged)} files, {sum(merged.values()):.0f} s")
