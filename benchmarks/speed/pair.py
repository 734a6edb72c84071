"""Whether a second worker slows the first: the same two trainings alone, then side by side.

Usage: ``python benchmarks/speed/pair.py [--repeats 1] [--out benchmarks/speed/results/<cpu>_<date>]``

``reproduce`` runs one training per core. If the two cores shared what a training is bound by
(an SMT core's units, a memory bus, a cache), each training of a pair would take longer than alone,
and the sidecars' times (recorded in pairs) would overstate what one training costs. This trains the
double pendulum's and Hénon–Heiles' HNN (seed 42; the same 4→64→64→64→1 network and pair count) one
after the other, then both at once in the pool ``reproduce`` uses, into a temporary store that is
deleted afterwards, and writes ``<out>/pair.json``: wall seconds of each, per round, and the CPU.
"""

from __future__ import annotations

import json
import os
import shutil
import statistics
import tempfile

import _common  # benchmarks/_common.py


def pick(registry, name: str, seed: int = 42):
    exp = registry.get(name)
    return next(j for j in exp.jobs(exp.preset()) if j.model.kind == "hnn" and j.train.seed == seed)


def main() -> None:
    args = _common.parser(__doc__, 1).parse_args()
    tmp = tempfile.mkdtemp(prefix="hnnbook-pair-")
    os.environ["HNNBOOK_STORE"] = tmp  # before hnnbook is imported; the spawned workers inherit it
    from hnnbook import host, runner
    from hnnbook.experiments import registry

    jobs = [pick(registry, "double_pendulum"), pick(registry, "henon_heiles")]
    rounds = []
    try:
        for _ in range(args.repeats):
            r = {}
            for tag, todo, n in (("alone", jobs[:1], 1), ("alone", jobs[1:], 1), ("pair", jobs, 2)):
                shutil.rmtree(tmp, ignore_errors=True)
                os.makedirs(tmp)
                for label, secs in runner._local(runner._run, todo, n):
                    r[f"{tag} {label}"] = secs
            rounds.append(r)
            print(r, flush=True)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    keys = list(rounds[0])
    med = {k: statistics.median(r[k] for r in rounds) for k in keys}
    slow = [med[f"pair {j.label}"] / med[f"alone {j.label}"] for j in jobs]
    out = {"cpu": host.describe()["cpu"], "cores": os.cpu_count(), "rounds": rounds, "median_s": med,
           "pair_over_alone": slow}
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "pair.json").write_text(json.dumps(out, indent=1) + "\n")
    print(f"{out['cpu']}: side by side each training takes "
          + ", ".join(f"{s:.2f}×" for s in slow) + " its time alone")


if __name__ == "__main__":
    main()
