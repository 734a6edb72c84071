"""hnnbook.cluster (issue 33): workers proven before they get work, and no wait on a cluster unbounded.

Each test starts real processes (a Dask scheduler in this process, ``dask worker`` processes,
``python -m hnnbook`` as a user runs it) on 127.0.0.1 only, and bounds every wait.
"""

import os
import shutil
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest

from hnnbook import cluster, host, store

REPO = Path(__file__).resolve().parents[1]


def _env(tmp_path, **extra):
    e = {k: v for k, v in os.environ.items() if k not in ("HNNBOOK_STORE", "PYTHONPATH")}
    e.update({"HNNBOOK_PROFILE": "quick", "HNNBOOK_STORE": str(tmp_path / "store"), "HNNBOOK_DASK_WAIT": "5",
              "PYTHONPATH": str(REPO), **extra})
    return e


def _cli(tmp_path, args, timeout=240, **extra):
    t0 = time.monotonic()
    out = subprocess.run([sys.executable, "-m", "hnnbook", *args], env=_env(tmp_path, **extra), cwd=REPO,
                         capture_output=True, text=True, timeout=timeout)
    return out, time.monotonic() - t0


def _worker(scheduler: str, tmp_path, code: Path = REPO, name: str = "w"):
    """A real `dask worker` process that imports the hnnbook under ``code``."""
    env = _env(tmp_path, PYTHONPATH=str(code))
    log = open(tmp_path / f"{name}.log", "w")
    proc = subprocess.Popen([sys.executable, "-m", "distributed.cli.dask_worker", scheduler, "--nthreads", "1",
                             "--nworkers", "1", "--no-nanny", "--name", name, "--no-dashboard"],
                            env=env, cwd=code, stdout=log, stderr=subprocess.STDOUT, start_new_session=True)
    proc.log = log
    return proc


def _stop(proc):
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    proc.log.close()


def _wait_workers(client, n, timeout=120):
    client.wait_for_workers(n, timeout=timeout)
    return sorted(client.scheduler_info(n_workers=-1)["workers"])


def _modified_copy(tmp_path) -> Path:
    """The package with Adam's learning rate x 1.5 in the training engine: the same store keys,
    other arithmetic (the defect's worker)."""
    code = tmp_path / "other"
    shutil.copytree(REPO / "hnnbook", code / "hnnbook", ignore=shutil.ignore_patterns("__pycache__"))
    training = code / "hnnbook" / "training.py"
    text = training.read_text()
    assert text.count("self._adam = (train_cfg.lr,") == 2
    training.write_text(text.replace("self._adam = (train_cfg.lr,", "self._adam = (1.5 * train_cfg.lr,"))
    return code


@pytest.mark.slow
def test_a_worker_with_modified_training_code_is_refused_in_one_line(tmp_path):
    """Item 1: a `dask worker` importing a copy of the package whose Adam step is 1.5x is refused
    before it gets work: alone, the run stops in one line (rc 2) naming the worker, the file that
    differs and the fingerprint, and nothing is stored; beside a worker of this code it is refused
    in one line and the proven worker trains everything, its sidecars carrying its address and
    this code's source digest."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=0, protocol="tcp://", host="127.0.0.1", dashboard_address=None) as lc, \
            Client(lc.scheduler_address) as client:
        bad = _worker(lc.scheduler_address, tmp_path, _modified_copy(tmp_path), "bad")
        try:
            [bad_addr] = _wait_workers(client, 1)
            out, _ = _cli(tmp_path, ["reproduce", "pendulum", "--jobs", "1", "--scheduler", lc.scheduler_address])
            err = out.stderr.strip()
            assert out.returncode == 2 and err.count("\n") == 0 and "Traceback" not in err, err[-1500:]
            assert f"worker {bad_addr}" in err and "training.py" in err and "fingerprint differs" in err, err
            assert not (tmp_path / "store" / "models").exists() or not list((tmp_path / "store").rglob("*.pt"))
            good = _worker(lc.scheduler_address, tmp_path, REPO, "good")
            try:
                [good_addr] = sorted(set(_wait_workers(client, 2)) - {bad_addr})
                out, _ = _cli(tmp_path, ["reproduce", "pendulum", "--jobs", "1", "--scheduler", lc.scheduler_address])
            finally:
                _stop(good)
        finally:
            _stop(bad)
    assert out.returncode == 0, out.stderr[-1500:]
    refusals = [line for line in out.stderr.splitlines() if "refusing" in line]
    assert len(refusals) == 1 and bad_addr in refusals[0] and "training.py" in refusals[0]
    sidecars = sorted((tmp_path / "store" / "models").rglob("*.json"))
    assert len(sidecars) == 4
    for side in sidecars:
        meta = store.read_json(side)
        assert meta["worker"] == {"address": good_addr, "source": host.source_digest()}


def test_the_fingerprint_is_compared_within_the_promise_the_platforms_allow():
    """Item 1: the comparison itself: this process's identity has no differences from itself; a
    changed source file, library, NUMERICS or fingerprint is named; on a platform promised only
    round-off, losses within 1e-12 pass and a 1e-9 change does not."""
    import copy

    mine = cluster.identity()
    assert cluster.differences(mine, copy.deepcopy(mine)) == []
    other = copy.deepcopy(mine)
    other["files"]["training.py"] = "0" * 64
    other["source"] = host.source_digest(other["files"])
    other["numerics"] += 1
    other["platform"]["versions"]["torch"] = "0.0"
    text = "; ".join(cluster.differences(mine, other))
    assert "training.py" in text and "NUMERICS" in text and "torch 0.0" in text
    assert cluster.differences(mine, [1, 2]) != []
    far = copy.deepcopy(mine)
    far["fingerprint"]["platform"]["openblas"] = ["another kernel"]  # round-off promise only
    far["fingerprint"]["weights_mlp"] = "f" * 16
    h = far["fingerprint"]["histories"]["mlp"]
    h[0][0] *= 1 + 1e-14
    assert cluster.differences(mine, far) == []
    h[0][0] *= 1 + 1e-9
    assert "beyond round-off" in "; ".join(cluster.differences(mine, far))
    same_platform = copy.deepcopy(mine)
    same_platform["fingerprint"]["weights_mlp"] = "f" * 16  # bits promised: any digest counts
    assert "weights_mlp" in "; ".join(cluster.differences(mine, same_platform))


def _listener(reply: bytes | None):
    """A TCP listener on 127.0.0.1 that accepts and then never answers (``reply`` None) or answers
    every connection with ``reply`` and keeps it open."""
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen()
    held = []

    def serve():
        while True:
            try:
                conn, _ = srv.accept()
            except OSError:
                return
            held.append(conn)
            if reply is not None:
                conn.recv(4096)
                conn.sendall(reply)
    threading.Thread(target=serve, daemon=True).start()
    return srv, held


@pytest.mark.parametrize("reply", [None, b"HTTP/1.0 200 OK\r\nContent-Type: text/html\r\n\r\n<html></html>"],
                         ids=["silent-listener", "http-server"])
@pytest.mark.slow
def test_a_listener_that_is_no_scheduler_is_one_line_within_the_wait(tmp_path, reply):
    """Item 5: a listener that accepts and never answers, and an HTTP server on the scheduler's
    port, each end the run with one line and rc 2 within a bounded time (HNNBOOK_DASK_WAIT=3),
    where `Client()` alone waited for ever."""
    srv, held = _listener(reply)
    try:
        out, secs = _cli(tmp_path, ["reproduce", "pendulum", "--scheduler", f"tcp://127.0.0.1:{srv.getsockname()[1]}"],
                         timeout=120, HNNBOOK_DASK_WAIT="3")
    finally:
        srv.close()
        for c in held:
            c.close()
    err = out.stderr.strip()
    assert out.returncode == 2 and "no Dask scheduler answered within 3 s" in err, err[-800:]
    assert err.count("\n") == 0 and "Traceback" not in err and secs < 60


def _busy(client) -> list[str]:
    """The workers training a job now."""
    return [a for a, ts in client.processing().items() if any("run_remote" in str(k) for k in ts)]


def _reproduce_once_busy(tmp_path, scheduler: str, client, wait: str):
    """`reproduce pendulum` on ``scheduler`` in the background, returned once a worker trains."""
    run = subprocess.Popen([sys.executable, "-m", "hnnbook", "reproduce", "pendulum", "--jobs", "1",
                            "--scheduler", scheduler], env=_env(tmp_path, HNNBOOK_DASK_WAIT=wait),
                           cwd=REPO, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline and not _busy(client):
        time.sleep(0.02)
    return run


@pytest.mark.slow
def test_a_run_whose_last_worker_dies_mid_task_says_so(tmp_path, monkeypatch):
    """Item 5: the only worker is killed while it trains: the run ends in one line (rc 2) saying no
    proven worker is left, within the wait, instead of waiting at 0/4 for ever; what finished is
    stored intact, and a rerun on a new worker completes."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=0, protocol="tcp://", host="127.0.0.1", dashboard_address=None) as lc, \
            Client(lc.scheduler_address) as client:
        w = _worker(lc.scheduler_address, tmp_path, REPO, "only")
        try:
            _wait_workers(client, 1)
            run = _reproduce_once_busy(tmp_path, lc.scheduler_address, client, wait="4")
            _stop(w)  # SIGKILL mid-task
            _, err = run.communicate(timeout=120)
        finally:
            _stop(w)
        lines = [x for x in err.splitlines() if "python -m hnnbook" in x]
        assert run.returncode == 2 and len(lines) == 1 and "no proven worker is left" in lines[0], err[-1500:]
        assert "Traceback" not in err
        w2 = _worker(lc.scheduler_address, tmp_path, REPO, "second")
        try:
            _wait_workers(client, 1)
            out, _ = _cli(tmp_path, ["reproduce", "pendulum", "--jobs", "1", "--scheduler", lc.scheduler_address])
        finally:
            _stop(w2)
    assert out.returncode == 0, out.stderr[-1500:]
    from hnnbook import upkeep

    monkeypatch.setenv("HNNBOOK_PROFILE", "quick")
    problems = [p for p in upkeep.verify(tmp_path / "store") if "reproduce pendulum`" in p]
    assert problems == [] and len(list((tmp_path / "store" / "models").rglob("*.pt"))) == 4


@pytest.mark.slow
def test_a_task_whose_worker_dies_is_rescheduled_on_another_proven_worker(tmp_path):
    """Item 5: with two proven workers, killing one mid-task costs nothing but time: Dask runs its
    task again on the other, and all four models are stored."""
    from distributed import Client, LocalCluster

    with LocalCluster(n_workers=0, protocol="tcp://", host="127.0.0.1", dashboard_address=None) as lc, \
            Client(lc.scheduler_address) as client:
        ws = {f"w{i}": _worker(lc.scheduler_address, tmp_path, REPO, f"w{i}") for i in range(2)}
        try:
            _wait_workers(client, 2)
            run = _reproduce_once_busy(tmp_path, lc.scheduler_address, client, wait="30")
            busy = _busy(client)
            _stop(ws[client.scheduler_info(n_workers=-1)["workers"][busy[0]]["name"]])
            _, err = run.communicate(timeout=300)
        finally:
            for w in ws.values():
                _stop(w)
    assert run.returncode == 0, err[-1500:]
    assert len(list((tmp_path / "store" / "models").rglob("*.pt"))) == 4
