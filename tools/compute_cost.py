"""The committed timings of chapter 07: every inference path timed the paper's way, with the
conditions they were measured under.

Usage: ``python tools/compute_cost.py [--out data/studies] [--calls 10000]``

Runs :func:`hnnbook.experiments.compute_cost.run` on the pendulum protocol's first-seed models
(10,000 steps of one trajectory after 1,000 warm-up steps, one torch thread, and all test
trajectories in one batch) and writes ``<out>/compute_cost.npz`` (the arrays) and
``<out>/compute_cost.json`` (the CPU, the core count, the load average before and after, the date
and the commit). Chapter 07 judges the paper's timing claims on these, read by
:func:`hnnbook.studies.compute_cost`; what it times live at build is shown as "this machine, now"
and never judged. Run it on a quiet machine and commit both files with the command in the message.
"""

from __future__ import annotations

import datetime
import os
import subprocess

import _common  # tools/_common.py

from hnnbook import config as C
from hnnbook import host, store
from hnnbook.experiments import compute_cost


def main() -> None:
    ap = _common.parser(__doc__, _common.STUDIES)
    ap.add_argument("--calls", type=int, default=10_000)
    args = ap.parse_args()
    before = os.getloadavg()
    res = compute_cost.run(C.pendulum(), calls=args.calls, warmup=args.calls // 10, batched_calls=args.calls // 10)
    after = os.getloadavg()
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=store.REPO).stdout.strip()
    args.out.mkdir(parents=True, exist_ok=True)
    store.write_arrays(args.out / "compute_cost.npz", dict(res.arrays))
    store.write_json(args.out / "compute_cost.json", {
        "cpu": host.describe()["cpu"], "cores": os.cpu_count(), "load_before": before[0], "load_after": after[0],
        "date": datetime.date.today().isoformat(), "commit": commit, "calls": args.calls,
        "command": "python tools/compute_cost.py"})
    print(f"wrote {args.out / 'compute_cost.npz'} and .json (load {before[0]:.2f} -> {after[0]:.2f})")


if __name__ == "__main__":
    main()
