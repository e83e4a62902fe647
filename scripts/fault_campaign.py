"""Run the fault-injection tests with more fault points and print the tally per fault class.

    python scripts/fault_campaign.py [--scale 4] [--json]

``--scale`` multiplies the number of fault points of every class in
``tests/test_fault_injection.py`` (full disk at random bytes of every stage, kills at random
moments, a random bit flipped in every dataset of every file kind, ...); the CI runs scale 1.
Every fault point must end in exit 2 with one error line (or, for kills and bit flips, in a kept
or identical result): a single lost or altered result fails the run.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scale", type=int, default=4)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    env = dict(os.environ, VTS_FAULT_SCALE=str(args.scale), CI="true")
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-s", "-p", "no:cacheprovider",
                           str(ROOT / "tests" / "test_fault_injection.py"),
                           str(ROOT / "tests" / "test_robustness_sigterm.py"),
                           str(ROOT / "tests" / "test_robustness_kill.py")],
                          cwd=ROOT, env=env, capture_output=True, text=True)
    rows = []
    for line in proc.stdout.splitlines():
        m = re.match(r"FAULTS class=(.+?) points=(\d+) one_line_exit_2=(\d+) lost_or_altered=(\d+)(.*)", line.strip())
        if m:
            extra = dict(kv.split("=", 1) for kv in m.group(5).split())
            rows.append({"class": m.group(1), "points": int(m.group(2)), "one_line_exit_2": int(m.group(3)),
                         "lost_or_altered": int(m.group(4)), **extra})
    summary = proc.stdout.strip().splitlines()[-1] if proc.stdout.strip() else ""
    print(f"{'fault class':48s} {'points':>6s} {'exit 2':>6s} {'lost':>5s}")
    for r in rows:
        print(f"{r['class']:48s} {r['points']:6d} {r['one_line_exit_2']:6d} {r['lost_or_altered']:5d}")
    print(f"total fault points {sum(r['points'] for r in rows)}; pytest: {summary}")
    if args.json:
        print(json.dumps({"benchmark": "fault_campaign", "scale": args.scale, "classes": rows,
                          "pytest_rc": proc.returncode}))
    if proc.returncode != 0:
        print(proc.stdout[-4000:], file=sys.stderr)
        sys.exit(proc.returncode)


if __name__ == "__main__":
    main()
