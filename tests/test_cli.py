"""hnnbook.cli: reproduce resumes, runs on a Dask cluster identically, verify names bad files."""

import json

import numpy as np
import pytest
import torch

from hnnbook import cli, cluster, runner, store, upkeep


def _weights(root):
    out = {}
    for p in sorted((root / "models").rglob("*.pt")):
        out[p.name] = store.read_state_dict(p)
    return out


@pytest.mark.slow
def test_dask_cluster_sweep_is_identical_to_local(tmp_path, monkeypatch):
    """A sweep run through a real distributed.LocalCluster (127.0.0.1, 2 worker processes) writes
    the same artifacts, bit for bit, as the local run."""
    from distributed import LocalCluster

    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path / "local"))
    runner.reproduce(["pendulum"], 1)
    local = _weights(tmp_path / "local")
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path / "dask"))
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster:
        runner.reproduce(["pendulum"], 1, scheduler=cluster.scheduler_address)
    remote = _weights(tmp_path / "dask")
    assert sorted(local) == sorted(remote) and len(local) == 4
    for name in local:
        for k in local[name]:
            assert torch.equal(local[name][k], remote[name][k]), (name, k)
    assert len(upkeep.verify(tmp_path / "dask")) == len(upkeep.verify(tmp_path / "local"))


@pytest.mark.slow
def test_parallel_reproduce_equals_serial(tmp_path, monkeypatch):
    """``reproduce --jobs 2`` (trainings, then evaluations, in a pool of 2 processes) writes the
    weights and the evaluated arrays of a serial run, bit for bit."""
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    names = ["pendulum", "separable"]
    runs = {}
    for n_jobs in (1, 2):
        root = tmp_path / f"jobs{n_jobs}"
        monkeypatch.setenv("HNNBOOK_STORE", str(root))
        runner.reproduce(names, n_jobs)
        arrays = {p.name: store.read_arrays(p) for p in sorted((root / "results").glob("*.npz"))}
        runs[n_jobs] = (_weights(root), arrays)
    (w1, a1), (w2, a2) = runs[1], runs[2]
    assert sorted(w1) == sorted(w2) and len(w1) == 6 and sorted(a1) == sorted(a2) and len(a1) == 2
    for name in w1:
        for k in w1[name]:
            assert torch.equal(w1[name][k], w2[name][k]), (name, k)
    for name in a1:
        assert sorted(a1[name]) == sorted(a2[name])
        for k in a1[name]:
            np.testing.assert_array_equal(a1[name][k], a2[name][k], err_msg=f"{name}:{k}")


@pytest.mark.slow
def test_reproduce_resumes_without_retraining(tmp_path, monkeypatch):
    """After a run, nothing is pending; deleting one model makes exactly that one pending again."""
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path))
    names = ["pendulum"]
    assert len(runner.pending_jobs(names)) == 4
    runner.reproduce(names, 1)
    assert runner.pending_jobs(names) == []
    victim = sorted((tmp_path / "models").rglob("*.pt"))[0]
    victim.unlink()
    assert [j.location()[0].name for j in runner.pending_jobs(names)] == [victim.name]


def test_cuda_jobs_train_on_the_torch_engine(tmp_path, monkeypatch):
    """``reproduce --device cuda`` asks for the same trainings on the torch engine (the only one
    off the CPU), under keys of their own; the CPU jobs keep the book's NumPy engine."""
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path))
    cpu, cuda = runner.pending_jobs(["pendulum"]), runner.pending_jobs(["pendulum"], "cuda")
    assert {j.train.engine for j in cpu} == {"numpy"} and {j.train.engine for j in cuda} == {"torch"}
    assert {j.train.device for j in cuda} == {"cuda"} and len(cpu) == len(cuda) == 4


@pytest.mark.slow
def test_verify_names_each_bad_file_and_the_fix(tmp_path, monkeypatch, capsys):
    """verify exits 1, naming a corrupted file, a missing one, a stale one and the command to fix them."""
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path))
    runner.reproduce(["pendulum"], 1)
    pts = sorted((tmp_path / "models").rglob("*.pt"))
    pts[0].write_bytes(b"not a model")
    pts[1].unlink()
    stale = tmp_path / "models" / "pendulum" / "mlp-seed1-n1-000000000000.pt"
    stale.write_bytes(b"x")
    problems = upkeep.verify(tmp_path)
    text = "\n".join(problems)
    assert f"{pts[0]}: checksum differs" in text and f"{pts[1]}: missing" in text and str(stale) not in text
    assert "python -m hnnbook reproduce pendulum" in text
    notes = "\n".join(upkeep.notes(tmp_path))  # an artifact of another config is a note with the fix, not a problem
    assert str(stale) in notes and "--prune" in notes
    assert cli.main(["verify"]) == 1
    assert "problem(s)" in capsys.readouterr().err


def _pendulum_problems(root):
    return [p for p in upkeep.verify(root) if "reproduce pendulum`" in p]


@pytest.mark.slow
def test_killed_reproduce_resumes_to_the_same_artifacts(tmp_path, monkeypatch):
    """SIGKILL a `reproduce` while it trains: what it had finished verifies intact, the training it
    was in leaves nothing behind, and rerunning gives exactly the artifacts of an uninterrupted run."""
    import os
    import signal
    import subprocess
    import sys
    import time

    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    env = dict(os.environ, HNNBOOK_PROFILE="quick", HNNBOOK_STORE=str(tmp_path / "killed"))
    cmd = [sys.executable, "-m", "hnnbook", "reproduce", "pendulum", "--jobs", "1"]
    proc = subprocess.Popen(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    models_dir = tmp_path / "killed" / "models"
    deadline = time.monotonic() + 300
    while not list(models_dir.rglob("*.json")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)  # the first model is written; the second is in training
    proc.wait()
    done = list(models_dir.rglob("*.pt"))
    assert 1 <= len(done) < 4, "the kill did not land mid-run"
    # besides artifacts only the store's lock files, and a temporary file if the kill hit a write
    assert not [p for p in models_dir.rglob("*") if p.is_file() and p.suffix not in (".pt", ".json", ".lock", ".tmp")]
    problems = _pendulum_problems(tmp_path / "killed")
    assert problems and all("missing" in p for p in problems), problems  # nothing corrupt, only not yet made
    subprocess.run(cmd, env=env, check=True, capture_output=True)
    assert not list(models_dir.rglob("*.tmp")), "the rerun removes leftovers of the killed writer"
    env_clean = dict(env, HNNBOOK_STORE=str(tmp_path / "clean"))
    subprocess.run(cmd, env=env_clean, check=True, capture_output=True)
    killed, clean = _weights(tmp_path / "killed"), _weights(tmp_path / "clean")
    assert killed.keys() == clean.keys() and len(clean) == 4
    for name in clean:
        for k in clean[name]:
            assert torch.equal(killed[name][k], clean[name][k]), (name, k)
    assert _pendulum_problems(tmp_path / "killed") == []


@pytest.mark.slow
def test_notebooks_are_byte_identical_when_executed_twice(tmp_path):
    """`notebooks` on an unchanged chapter writes the same bytes again: outputs are deterministic,
    cell ids derive from the source and no clock is recorded (the book builds twice the same)."""
    import shutil
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    (tmp_path / "chapters").mkdir()
    (tmp_path / "_toc.yml").write_text("format: jb-book\nroot: chapters/01_method\n")
    shutil.copy(root / "chapters" / "01_method.md", tmp_path / "chapters")
    out = tmp_path / "chapters" / "01_method.ipynb"
    cli.notebooks(tmp_path, [])
    first = out.read_bytes()
    cli.notebooks(tmp_path, [])
    assert out.read_bytes() == first
    assert b'"iopub.execute_input"' not in first


def test_notebook_kernels_import_this_checkout(tmp_path):
    """`notebooks` runs its kernels on the hnnbook it belongs to, whatever an editable install
    elsewhere points at (once, kernels imported another checkout and stored its outputs)."""
    from pathlib import Path

    import jupytext

    import hnnbook

    (tmp_path / "chapters").mkdir()
    (tmp_path / "_toc.yml").write_text("format: jb-book\nroot: chapters/probe\n")
    header = (Path(__file__).resolve().parent.parent / "chapters" / "01_method.md").read_text().split("---\n")[1]
    (tmp_path / "chapters" / "probe.md").write_text(
        f"---\n{header}---\n\n```{{code-cell}} ipython3\nimport hnnbook\nprint(hnnbook.__file__)\n```\n")
    cli.notebooks(tmp_path, [])
    cells = jupytext.read(tmp_path / "chapters" / "probe.ipynb").cells
    out = next(c for c in cells if c.cell_type == "code").outputs[0]["text"].strip()
    assert Path(out).resolve() == Path(hnnbook.__file__).resolve()


# --- issue 13: one line and an exit code for every expected failure ----------------------------

def _cli(args, **env):
    import os
    import subprocess
    import sys

    e = dict(os.environ, **env)
    return subprocess.run([sys.executable, "-m", "hnnbook", *args], env=e, capture_output=True, text=True, timeout=300)


def test_expected_errors_are_one_line_with_their_exit_code(tmp_path, monkeypatch, capsys):
    """Defect 8: a bad profile exits 2 in one line; a diverged training 4; Ctrl-C 130, saying that
    finished models are kept; a store error 3. None prints a traceback."""
    from hnnbook.training import TrainingDiverged

    out = _cli(["verify"], HNNBOOK_PROFILE="bogus")
    assert out.returncode == 2 and out.stderr.count("\n") == 1 and "HNNBOOK_PROFILE='bogus'" in out.stderr
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path))
    for exc, code, text in ((TrainingDiverged("non-finite training loss nan for system=pendulum"), 4, "diverged"),
                            (KeyboardInterrupt(), 130, "finished so far is kept"),
                            (cli.store.StoreError(tmp_path, "the store is not writable"), 3, str(tmp_path))):
        def boom(*a, exc=exc, **k):
            raise exc
        monkeypatch.setattr(cli, "reproduce", boom)
        assert cli.main(["reproduce", "pendulum"]) == code
        err = capsys.readouterr().err
        assert text in err and "Traceback" not in err and err.count("\n") == 1


def test_an_artifact_from_a_worker_is_checked_against_what_was_asked(tmp_path, monkeypatch):
    """Defect 2: a worker's sidecar with another key, or weights that do not match it, stop the run
    with one line naming the worker; so does one trained by other source code (issue 33, item 1)."""
    import hashlib

    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path))
    job = runner.pending_jobs(["pendulum"])[0]
    path, key = job.location()
    weights = b"weights"
    good = {"key": key, "weights": path.name, "sha256": hashlib.sha256(weights).hexdigest(),
            "worker": {"address": "tcp://w1:1", "source": cluster.host.source_digest()}}
    cluster.check_remote(job, weights, json.dumps(good).encode(), "tcp://w1:1")
    for meta, text in ((dict(good, key="f" * 64), "under key ffffffffffff"),
                       (dict(good, sha256="0" * 64), "do not match their sidecar"),
                       (dict(good, worker={"address": "x", "source": "e" * 64}), "by source eeeeeeeeeeee"),
                       ({k: v for k, v in good.items() if k != "worker"}, "by source None")):
        with pytest.raises(cli.store.StoreError, match=f"worker tcp://w2:2 .*{text}"):
            cluster.check_remote(job, weights, json.dumps(meta).encode(), "tcp://w2:2")
    with pytest.raises(cli.store.StoreError, match="unreadable sidecar"):
        cluster.check_remote(job, weights, b"{trunc", "tcp://w3:3")


@pytest.mark.slow
def test_a_scheduler_that_cannot_serve_is_one_line_and_exit_2(tmp_path):
    """Defect 3: no workers within the wait, a closed port and a listener that is not Dask each exit 2
    with one line, within a bounded time."""
    import socket
    import threading

    from distributed import LocalCluster

    env = dict(HNNBOOK_PROFILE="quick", HNNBOOK_STORE=str(tmp_path), HNNBOOK_DASK_WAIT="3")
    with LocalCluster(n_workers=0, protocol="tcp://", dashboard_address=None) as cluster:
        out = _cli(["reproduce", "pendulum", "--scheduler", cluster.scheduler_address], **env)
    assert out.returncode == 2 and "no workers" in out.stderr and "Traceback" not in out.stderr, out.stderr[-500:]
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()  # nothing listens there now
    out = _cli(["reproduce", "pendulum", "--scheduler", f"tcp://127.0.0.1:{port}"], **env)
    assert out.returncode == 2 and "no Dask scheduler answered" in out.stderr and "Traceback" not in out.stderr

    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()

    def junk():
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            conn.sendall(b"\xff" * 64)
            conn.close()
    threading.Thread(target=junk, daemon=True).start()
    out = _cli(["reproduce", "pendulum", "--scheduler", f"tcp://127.0.0.1:{srv.getsockname()[1]}"], **env)
    srv.close()
    assert out.returncode == 2 and "Traceback" not in out.stderr, out.stderr[-800:]
    assert out.stderr.strip().count("\n") == 0, out.stderr[-800:]


@pytest.mark.slow
def test_quick_profile_prune_in_a_clone_leaves_the_committed_store(tmp_path):
    """The issue's done-when: `HNNBOOK_PROFILE=quick python -m hnnbook reproduce pendulum --prune`
    without HNNBOOK_STORE touches no file under data/ (it writes _store/quick)."""
    import subprocess
    import sys

    clone = tmp_path / "c"
    subprocess.run(["git", "clone", "-q", str(cli.store.REPO), str(clone)], check=True)
    before = sorted(p.relative_to(clone) for p in (clone / "data").rglob("*") if p.is_file())
    import os
    env = {k: v for k, v in os.environ.items() if k not in ("HNNBOOK_STORE", "PYTHONPATH")}
    env.update(HNNBOOK_PROFILE="quick", PYTHONPATH=str(clone))
    out = subprocess.run([sys.executable, "-m", "hnnbook", "reproduce", "pendulum", "--jobs", "1", "--prune"],
                         cwd=clone, env=env, capture_output=True, text=True, timeout=600)
    assert out.returncode == 0, out.stderr[-1000:]
    after = sorted(p.relative_to(clone) for p in (clone / "data").rglob("*") if p.is_file())
    assert after == before and (clone / "_store" / "quick" / "results").is_dir()


@pytest.mark.parametrize("argv, text", [
    (["reproduce", "nope"], "unknown experiment 'nope'"),
    (["reproduce", "--jobs", "0"], "--jobs=0"),
    (["reproduce", "--jobs", "x"], "invalid int value"),
    (["notebooks", "99_nothing"], "unknown chapter '99_nothing'"),
    (["frobnicate"], "invalid choice"),
    (["reproduce", "--device", "tpu"], "invalid choice: 'tpu' (choose from 'cpu', 'cuda')"),
    (["reproduce", "--yes"], "--yes is invalid without --prune"),
    (["verify", "--reevaluate", "separable", "nope"], "--reevaluate: unknown experiment 'nope'"),
    (["verify", "--reevaluate", "--jobs", "0"], "--jobs=0"),
    (["verify", "--fresh-seeds", "1"], "--fresh-seeds=1 is invalid: allowed an integer >= 1, with --reevaluate"),
    (["verify", "--reevaluate", "--fresh-seeds", "0"], "--fresh-seeds=0 is invalid"),
])
def test_cli_bad_arguments_exit_2_with_one_line(argv, text, capsys):
    """Bad CLI arguments exit with code 2 and a readable message, not a traceback."""
    from hnnbook.cli import main
    with pytest.raises(SystemExit) as e:
        main(argv)
    assert e.value.code == 2
    err = capsys.readouterr().err
    assert text in err and "Traceback" not in err
    assert err.count("\n") == 1 and "(see python -m hnnbook" in err  # one line, not argparse's usage block


@pytest.mark.slow
def test_verify_reevaluates_the_named_experiments_alone(capsys):
    """``verify --reevaluate separable`` checks the committed store, then evaluates that result
    alone again and finds it bit-identical (the check of a change that touches one experiment)."""
    from hnnbook.cli import main
    from hnnbook.reproduction import identical, not_promised

    assert main(["verify", "--reevaluate", "separable", "--jobs", "1"]) == 0
    lines = [x for x in capsys.readouterr().err.splitlines() if x.startswith("verify --reevaluate: separable")]
    assert len(lines) == 1
    line = lines[0].removeprefix("verify --reevaluate: ")
    assert identical(line) or not_promised(line)  # bits where the result's platform promises them here


@pytest.mark.parametrize("forced", [None, "Haswell"])
def test_verify_reevaluate_says_to_unset_an_openblas_coretype_that_withheld_the_bits(forced, capsys, monkeypatch):
    """Where the bits were withheld because this environment's OPENBLAS_CORETYPE chose OpenBLAS's
    kernel, the summary says that unsetting it here is the check; elsewhere it says only to use a
    machine like the result's."""
    import hnnbook.cli as cli
    from hnnbook import host

    if forced:
        monkeypatch.setenv("OPENBLAS_CORETYPE", forced)
    else:
        monkeypatch.delenv("OPENBLAS_CORETYPE", raising=False)
    here = dict(host.describe(), openblas=["openblas 0.3.31 (X)"], openblas_coretype_env=forced)
    _, why = host.bit_promise(dict(here, openblas=["openblas 0.3.31 (SkylakeX)"], openblas_coretype_env=None), here)
    line = f"pendulum: 1 of 3 arrays differ (a), at most 1e-10 relative (a); bits not promised on this platform: {why[0]}; evaluated again in 1 s"
    monkeypatch.setattr(cli, "reevaluate", lambda names, jobs, fresh_seeds=None: [line])
    assert cli.main(["verify", "--reevaluate", "pendulum", "--jobs", "1"]) == 0
    (summary,) = [x for x in capsys.readouterr().err.splitlines() if "result(s) were computed on a platform" in x]
    assert summary.endswith("(their sidecars' `platform`)") == (forced is None)
    if forced:
        assert "or here with OPENBLAS_CORETYPE unset (it is 'Haswell'" in summary and "env -u OPENBLAS_CORETYPE" in summary


@pytest.mark.skipif(__import__("torch").cuda.is_available(), reason="checks the refusal on a machine without CUDA")
def test_cuda_refused_cleanly_without_a_gpu(capsys):
    """Asking for CUDA where there is none is a one-line usage error, not a torch traceback."""
    from hnnbook.cli import main
    with pytest.raises(SystemExit) as e:
        main(["reproduce", "--device", "cuda"])
    assert e.value.code == 2 and "no CUDA device" in capsys.readouterr().err


def test_version_list_and_a_profile_that_may_not_write_the_committed_notebooks(capsys, monkeypatch):
    """``--version`` names the package version; ``list`` names every stored experiment with its
    trainings; ``notebooks`` under a non-full profile is a usage error, before anything runs."""
    from importlib.metadata import version

    from hnnbook.cli import main
    from hnnbook.experiments import registry

    with pytest.raises(SystemExit) as e:
        main(["--version"])
    assert e.value.code == 0 and capsys.readouterr().out.strip() == f"hnnbook {version('hnnbook')}"
    assert main(["list"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert [line.split()[0] for line in out] == list(registry.EXPERIMENTS)
    assert all("trainings" in line for line in out)
    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    assert main(["notebooks", "03_long_horizon"]) == 2  # refused before the table of contents is read
    assert "HNNBOOK_PROFILE='quick' is invalid for `notebooks`" in capsys.readouterr().err


def test_help_lists_the_exit_codes_and_every_subcommand_says_what_it_does(capsys):
    """--help ends with the exit codes main() returns; each subcommand has a description of its own."""
    from hnnbook.cli import EXIT, _parser

    parser = _parser()
    text = parser.format_help()
    assert all(f"{code} " in text for code in EXIT.values()) and "exit codes:" in text
    subs = next(a for a in parser._actions if a.dest == "command").choices
    assert set(subs) == {"list", "reproduce", "verify", "notebooks", "pdf", "jupyter-settings"}
    for name, sp in subs.items():
        assert sp.description and len(sp.description) > 40, name
    assert "Full profile only" in subs["notebooks"].description and "overwriting" in subs["notebooks"].description


def test_help_and_version_answer_without_importing_torch_or_the_experiments():
    """Issues 32 and 34: ``python -m hnnbook --help`` and ``--version`` are answered by the light
    parser before anything heavy is imported (they took 9-15 s when they imported torch), and that
    parser's top-level help is the full one's, word for word."""
    import subprocess
    import sys

    from hnnbook import cli, cli_parser

    probe = ("import runpy, sys; sys.argv = ['hnnbook', '{}']\n"
             "try:\n    runpy.run_module('hnnbook', run_name='__main__')\nexcept SystemExit as e:\n"
             "    print(e.code, sorted(m for m in ('torch', 'matplotlib', 'hnnbook.experiments') if m in sys.modules))")
    for flag in ("--help", "--version"):
        out = subprocess.run([sys.executable, "-c", probe.format(flag)], capture_output=True, text=True, check=True)
        assert out.stdout.strip().splitlines()[-1] == "0 []", (flag, out.stdout[-300:], out.stderr[-300:])
    assert cli._parser().format_help() == cli_parser.parser().format_help()


def test_a_dry_run_lists_what_would_train_and_its_time_by_the_sidecars_and_trains_nothing(tmp_path, monkeypatch,
                                                                                         capsys):
    """``reproduce --dry-run``: per experiment its trainings, stored and to train; the wall time of
    what would train and of a cold run at ``--jobs``, from the stored sidecars' train_seconds (the
    longest first onto the least loaded worker); an empty store trains the lot, of unknown time,
    and is left empty."""
    import json

    from hnnbook.cli import main
    from hnnbook.runner import _duration, _makespan, queued_jobs

    assert main(["reproduce", "pendulum", "--dry-run", "--jobs", "3"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert out[0].split()[:7] == ["pendulum", "10", "trainings,", "10", "stored,", "0", "to"]
    seconds = [json.loads(j.location()[0].with_suffix(".json").read_text())["train_seconds"]
               for j in queued_jobs(["pendulum"])]
    assert out[1].startswith("would train now: 0 models, about 0 s at --jobs 3")
    assert out[2].startswith(f"a cold run would train: 10 models, about {_duration(_makespan(seconds, 3))} at --jobs 3")
    assert _makespan([5.0, 4.0, 3.0, 3.0], 2) == 8.0 and _makespan([5.0], 4) == 5.0
    monkeypatch.setenv("HNNBOOK_STORE", str(tmp_path))
    assert main(["reproduce", "pendulum", "--dry-run"]) == 0
    out = capsys.readouterr().out.splitlines()
    assert "0 stored,   10 to train" in out[0] and "(plus 10 of a shape with no stored time)" in out[1]
    assert list(tmp_path.rglob("*.pt")) == []
