"""The claims ledger (issue 29, item 7): every check of the book, held against the committed copy
``tests/claims_ledger.json``, so a verdict that moves fails naming its claim (not as a text diff of
a notebook). After a change that is meant to move verdicts, rewrite the copy with
``python tests/test_ledger.py --write`` and say in the commit which moved and why."""

import json
import math
import sys
from pathlib import Path

import pytest

LEDGER = Path(__file__).with_name("claims_ledger.json")
#: Numbers agree to this relative tolerance (the stored results are bit-identical on the platform
#: that made them and agree to round-off elsewhere; see the README's reproduction promise).
RTOL = 1e-9


def _numbers(record: dict) -> list[float]:
    ours, band = record["ours"] or [], record["band"] or []
    return [x for x in (record["paper"], record["spread"], record["null"], *ours, *band) if x is not None]


@pytest.mark.slow
def test_every_verdict_is_the_committed_one():
    from hnnbook import scorecard

    now = {r["anchor"]: r for r in json.loads(json.dumps(scorecard.ledger()))}
    then = {r["anchor"]: r for r in json.loads(LEDGER.read_text())}
    assert sorted(now) == sorted(then), f"checks added {sorted(set(now) - set(then))}, gone {sorted(set(then) - set(now))}"
    moved = [f"{a} ({then[a]['statement']!r}): {then[a]['verdict']} -> {now[a]['verdict']}"
             for a in then if now[a]["verdict"] != then[a]["verdict"]]
    assert not moved, "verdicts moved: " + "; ".join(moved)
    for a, r in now.items():
        assert {k: v for k, v in r.items() if k not in ("ours", "band", "paper", "spread", "null")} == \
            {k: v for k, v in then[a].items() if k not in ("ours", "band", "paper", "spread", "null")}, a
        old, new = _numbers(then[a]), _numbers(r)
        assert len(old) == len(new) and all(
            x == y or (math.isnan(x) and math.isnan(y)) or math.isclose(x, y, rel_tol=RTOL)
            for x, y in zip(old, new, strict=True)), a


if __name__ == "__main__" and "--write" in sys.argv:
    from hnnbook import scorecard

    LEDGER.write_text(json.dumps(scorecard.ledger(), indent=1, ensure_ascii=False, allow_nan=True) + "\n")
    print(f"wrote {LEDGER}")
