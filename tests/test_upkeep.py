"""hnnbook.upkeep and the commands built on it (issue 33): a prune that asks, repairs that repair,
a verify that never crashes nor skips in silence, and one-line errors from the rest of the CLI."""

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import torch

from hnnbook import cli, runner, store, upkeep

REPO = Path(__file__).resolve().parents[1]


@pytest.fixture
def quick_store(tmp_path, monkeypatch):
    """The quick profile's pendulum, reproduced into a scratch store."""
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path / "store"))
    runner.reproduce(["pendulum"], 1)
    return tmp_path / "store"


def _pendulum(root: Path) -> list[str]:
    """verify's problems with the pendulum experiment (the only one the scratch store holds)."""
    return [p for p in upkeep.verify(root) if "reproduce pendulum`" in p]


def _files(root: Path) -> list[Path]:
    return sorted(p.relative_to(root) for p in root.rglob("*") if p.is_file())


def test_prune_on_a_copy_of_the_committed_store_under_quick_removes_nothing(tmp_path, monkeypatch, capsys):
    """Item 2: a copy of data/ used as a quick-profile store lost every file to `--prune`; now
    `--prune`, `--prune --yes` and `--prune --dry-run` remove nothing from it, and the first two say
    why in one line (rc 2)."""
    copy = tmp_path / "copy"
    shutil.copytree(store.COMMITTED, copy)
    before = _files(copy)
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    monkeypatch.setenv("HNNBOOK_STORE", str(copy))
    monkeypatch.setattr(cli, "reproduce", lambda *a, **k: None)  # the trainings are not what is tested
    for extra in ([], ["--yes"]):
        assert cli.main(["reproduce", "pendulum", "--prune", *extra]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and "holds" in err and "committed store" in err and "removed nothing" in err
    assert cli.main(["reproduce", "--prune", "--dry-run"]) == 2
    assert _files(copy) == before and len(before) == len(_files(store.COMMITTED))


def test_prune_keeps_what_another_profile_reads_unless_told_yes(quick_store, monkeypatch, capsys):
    """Item 2: under the full profile, a store holding the quick profile's artifacts lists them as
    read under 'quick' and removes nothing; `--dry-run` lists and removes nothing; `--yes` removes
    them; what no profile reads (a stale name, a leftover) goes without asking."""
    before = _files(quick_store)
    monkeypatch.setenv("HNNBOOK_PROFILE", "full")
    monkeypatch.setattr(cli, "reproduce", lambda *a, **k: None)
    assert cli.main(["reproduce", "--prune"]) == 0
    err = capsys.readouterr().err
    first = next(p for p in before if p.suffix == ".pt")
    assert f"would remove {quick_store / first} (read under profile quick)" in err
    assert "removed nothing" in err and "--yes" in err and _files(quick_store) == before
    assert cli.main(["reproduce", "--prune", "--dry-run"]) == 0 and _files(quick_store) == before
    assert cli.main(["reproduce", "--prune", "--yes"]) == 0
    gone = set(before) - set(_files(quick_store))
    assert {".pt", ".json", ".npz"} <= {p.suffix for p in gone} <= {".pt", ".json", ".npz", ".lock"}
    assert f"{len(gone)} file(s) removed" in capsys.readouterr().err
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    stale = quick_store / "models" / "pendulum" / "mlp-seed9-n9-000000000000.pt"
    stale.write_bytes(b"x")
    assert upkeep.prune_plan(quick_store).refusal(yes=False) is None  # no profile reads it
    assert cli.main(["reproduce", "--prune"]) == 0 and not stale.exists()
    with pytest.raises(SystemExit):
        cli.main(["reproduce", "--yes"])  # --yes and --dry-run only with --prune


def test_a_sidecar_with_a_broken_field_is_rebuilt_by_reproduce(quick_store):
    """Item 3: a sidecar without 'history' was never rebuilt (`reproduce` stopped with rc 3 every
    time); now verify names it, reproduce moves the bad pair aside and retrains it (the same
    bits), and verify is then clean, noting what was set aside."""
    side = sorted((quick_store / "models").rglob("*.json"))[0]
    weights = side.with_suffix(".pt")
    old = store.read_state_dict(weights)
    meta = json.loads(side.read_text())
    del meta["history"]
    side.write_text(json.dumps(meta))
    problems = _pendulum(quick_store)
    assert len(problems) == 1 and f"{weights}: sidecar lacks 'history'" in problems[0]
    assert cli.main(["reproduce", "pendulum", "--jobs", "1"]) == 0
    assert _pendulum(quick_store) == []
    new = store.read_state_dict(weights)
    assert all(torch.equal(old[k], new[k]) for k in old)
    kept = [p for p in (quick_store / store.SET_ASIDE).rglob("*") if p.is_file()]
    assert sorted(p.name for p in kept) == sorted([weights.name, side.name, weights.name + ".why"])
    assert "lacks 'history'" in next(p for p in kept if p.suffix == ".why").read_text()
    assert "set aside by a repair (sidecar lacks 'history')" in "\n".join(upkeep.notes(quick_store))


def test_an_evaluated_result_with_a_broken_sidecar_is_evaluated_again(quick_store):
    """Item 3, for results: a result sidecar without 'models' is named by verify, and `reproduce`
    moves it aside and evaluates it again to the same arrays."""
    side = next((quick_store / "results").glob("pendulum-*.json"))
    arrays = store.read_arrays(side.with_suffix(".npz"))
    side.write_text(json.dumps({k: v for k, v in json.loads(side.read_text()).items() if k != "models"}))
    assert any("sidecar lacks 'models'" in p for p in _pendulum(quick_store))
    with pytest.warns(UserWarning, match="sidecar lacks 'models'.*evaluating it again"):
        assert cli.main(["reproduce", "pendulum", "--jobs", "1"]) == 0
    assert _pendulum(quick_store) == []
    again = store.read_arrays(side.with_suffix(".npz"))
    assert sorted(again) == sorted(arrays) and all(
        (again[k] == arrays[k]).all() or (again[k] != again[k]).any() for k in arrays)
    assert len(list((quick_store / store.SET_ASIDE).rglob("*.why"))) == 1


@pytest.mark.parametrize("damage", ["list", "kernel_revision", "truncated", "stray_json", "stray_dir"])
def test_verify_never_crashes_and_names_each_bad_file(quick_store, damage, capsys):
    """Item 4: a sidecar of the wrong shape ([1, 2, 3]), kernel_revision={}, a truncated sidecar and
    a stray *.json under models/ crashed verify or ended it with a raw JSON error; each is now a
    problem naming its path, or a note naming a file as not the store's, with the summary."""
    side = sorted((quick_store / "models").rglob("*.json"))[0]
    if damage == "list":
        side.write_text("[1, 2, 3]")
    elif damage == "kernel_revision":
        side.write_text(json.dumps(dict(json.loads(side.read_text()), kernel_revision={})))
    elif damage == "truncated":
        side.write_text(side.read_text()[:100])
    elif damage == "stray_json":
        (side.parent / "notes.json").write_text("[not json")
    else:
        (quick_store / "models" / "mine").mkdir()
        (quick_store / "models" / "mine" / "x.json").write_text("{}")
    assert cli.main(["verify"]) == 1  # the other experiments are missing from this store
    err = capsys.readouterr().err
    assert "Traceback" not in err and "artifacts expected" in err.splitlines()[-1]
    problems = _pendulum(quick_store)
    if damage.startswith("stray"):
        assert problems == [] and "not the store's" in err
    else:
        assert len(problems) == 1 and f"{side.with_suffix('.pt')}:" in problems[0]


def test_retrain_and_reevaluate_say_why_they_did_not_run(quick_store, capsys):
    """Item 6: with a problem in the store, `verify --retrain --reevaluate` skipped both in silence;
    now each says it did not run and why."""
    sorted((quick_store / "models").rglob("*.pt"))[0].write_bytes(b"bad")
    assert cli.main(["verify", "--retrain", "--reevaluate"]) == 1
    err = capsys.readouterr().err
    for flag in ("--reevaluate", "--retrain"):
        assert f"verify {flag}: not run: the store has" in err


def _toc(root: Path, text: str, chapters=None):
    root.mkdir(parents=True, exist_ok=True)
    (root / "_toc.yml").write_text(text)
    for name, source in (chapters or {}).items():
        (root / "chapters").mkdir(exist_ok=True)
        (root / "chapters" / f"{name}.md").write_text(
            "---\njupytext:\n  text_representation:\n    extension: .md\n    format_name: myst\n"
            "kernelspec:\n  display_name: Python 3\n  language: python\n  name: python3\n---\n\n"
            f"```{{code-cell}} ipython3\n{source}\n```\n")


def test_notebooks_errors_are_one_line(tmp_path, monkeypatch, capsys):
    """Item 7: a malformed _toc.yml (61 lines of yaml traceback), a chapter it names that is missing
    (FileNotFoundError) and a failing cell (CellExecutionError) are each one line and rc 2."""
    monkeypatch.delenv("HNNBOOK_PROFILE", raising=False)
    monkeypatch.delenv("HNNBOOK_STORE", raising=False)
    cases = {"malformed": ("root: [unclosed\n", None, "cannot read the chapters"),
             "missing": ("root: chapters/00_gone\n", None, "FileNotFoundError"),
             "failing": ("root: chapters/00_fails\n", {"00_fails": "1 / 0"}, "00_fails.md: a cell failed")}
    for name, (toc, chapters, text) in cases.items():
        _toc(tmp_path / name, toc, chapters)
        monkeypatch.setattr(cli, "BOOK", tmp_path / name)
        assert cli.main(["notebooks"]) == 2, name
        err = capsys.readouterr().err
        lines = [x for x in err.splitlines() if x.startswith("python -m hnnbook")]
        assert len(lines) == 1 and text in lines[0] and "Traceback" not in err, (name, err[-800:])
    assert "ZeroDivisionError" in lines[0]


@pytest.mark.slow
def test_ctrl_c_with_two_jobs_is_one_line_without_worker_tracebacks(tmp_path):
    """Item 7: Ctrl-C (SIGINT to the whole process group, as a terminal sends it) during
    `reproduce --jobs 2` printed every worker's traceback; now it is one line and rc 130, and a
    rerun completes the store."""
    env = {k: v for k, v in os.environ.items() if k not in ("HNNBOOK_STORE", "PYTHONPATH")}
    env.update(HNNBOOK_PROFILE="quick", HNNBOOK_STORE=str(tmp_path / "s"), PYTHONPATH=str(REPO))
    cmd = [sys.executable, "-m", "hnnbook", "reproduce", "pendulum", "separable", "--jobs", "2"]
    proc = subprocess.Popen(cmd, env=env, cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline and proc.poll() is None and not list((tmp_path / "s").rglob(".*.lock")):
        time.sleep(0.02)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    lines = [x for x in err.splitlines() if "python -m hnnbook" in x]
    assert proc.returncode == 130 and len(lines) == 1 and "interrupted" in lines[0], err[-1500:]
    assert "Traceback" not in err and "KeyboardInterrupt" not in err, err[-1500:]
    assert subprocess.run(cmd, env=env, cwd=REPO, capture_output=True, timeout=600).returncode == 0


def test_a_committed_study_is_the_stores_and_never_an_orphan(tmp_path):
    """data/studies/*.json (hnnbook.studies) is named by the store: verify notes nothing about it and
    --prune never lists it, where a stranger beside it is noted and left alone."""
    from hnnbook import upkeep

    study, stranger = tmp_path / "studies" / "lnn_guard.json", tmp_path / "studies" / "notes.txt"
    study.parent.mkdir()
    study.write_text("{}")
    stranger.write_text("mine")
    assert upkeep.owned(study, tmp_path) == "study" and upkeep.owned(stranger, tmp_path) is None
    assert study not in upkeep.orphans(tmp_path)
    said = "\n".join(upkeep.notes(tmp_path))
    assert str(study) not in said and f"{stranger}: not the store's" in said
