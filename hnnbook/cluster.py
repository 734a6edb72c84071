"""Trainings on a Dask cluster, with workers proven to run this code's arithmetic before they get work.

Contract:
- :func:`connect` answers within ``HNNBOOK_DASK_WAIT`` seconds (default 60) or raises
  :class:`ClusterError`: a bounded handshake first (a listener that never answers, or an HTTP
  server on the port, is refused, not waited on), then the client, then the first worker.
- :func:`prove` runs :func:`identity` on every worker and compares it with the client's: the
  package version, the digest of every source file (:func:`hnnbook.host.source_files`), the
  numerics version, the pinned libraries (and Dask's own version check), and the numerics
  fingerprint (:func:`hnnbook.reproduction.fingerprint`) within the promise the two platforms
  allow (:func:`hnnbook.host.bit_promise`: every digest equal, or the first epochs' losses within
  :data:`hnnbook.reproduction.ROUNDOFF_RTOL`). A worker that differs is refused in one line
  naming it and what differs; tasks go to the proven workers only.
- :func:`train` gathers the artifacts as they finish, checks each against what was asked
  (:func:`check_remote`: the key, the checksum, and the worker's source digest that its sidecar
  carries), and stops in one line when no proven worker is left for longer than the wait, or when
  Dask gave up on a task whose workers died; finished artifacts are kept.
"""

from __future__ import annotations

import asyncio
import functools
import hashlib
import json
import os
import tempfile
import time
from pathlib import Path

from hnnbook import host, store


class ClusterError(Exception):
    """A cluster that cannot serve this run (exit code 2, one line)."""


def dask_wait() -> float:
    """Seconds to wait for a scheduler's handshake, for its first worker, for a proof and for a
    worker to come back (``HNNBOOK_DASK_WAIT``, default 60)."""
    raw = os.environ.get("HNNBOOK_DASK_WAIT", "60")
    try:
        value = float(raw)
    except ValueError:
        value = -1.0
    if not 0 < value < float("inf"):
        raise ClusterError(f"HNNBOOK_DASK_WAIT={raw!r} is invalid: allowed a number of seconds > 0")
    return value


async def _handshake(address: str, wait: float) -> dict:
    from distributed.core import rpc

    r = rpc(address, timeout=wait)
    try:
        return await r.identity()
    finally:
        await r.close_rpc()


def connect(scheduler: str):
    """A Dask client of ``scheduler`` with at least one worker, each step bounded by :func:`dask_wait`.

    Raises:
        ClusterError: no scheduler answered (refused, silent, not Dask), or it has no workers.
    """
    from distributed import Client

    wait = dask_wait()
    try:
        ident = asyncio.run(asyncio.wait_for(_handshake(scheduler, wait), wait))
        if not isinstance(ident, dict) or ident.get("type") != "Scheduler":
            raise ValueError(f"it answered as {str(ident)[:80]!r}, not as a Dask scheduler")
        client = Client(scheduler, timeout=wait)
    except Exception as e:  # refused, silent, or not a Dask scheduler: one line, not a traceback
        detail = str(e).splitlines()[0] if str(e) else "no detail"
        raise ClusterError(f"--scheduler {scheduler}: no Dask scheduler answered within {wait:g} s "
                           f"({type(e).__name__}: {detail[:200]})") from None
    try:
        client.wait_for_workers(1, timeout=wait)
    except Exception:
        client.close()
        raise ClusterError(f"--scheduler {scheduler}: the scheduler has no workers after {wait:g} s "
                           "(start some with `dask worker ADDRESS`)") from None
    return client


@functools.cache
def identity() -> dict:
    """What decides this process's arithmetic: package version, source digests, numerics version,
    platform (with the library versions) and the numerics fingerprint. Computed once a process
    (the fingerprint trains two epochs of two models: about 3 s)."""
    from importlib.metadata import PackageNotFoundError, version

    from hnnbook import reproduction

    try:
        package = version("hnnbook")
    except PackageNotFoundError:
        package = "unknown"
    files = host.source_files()
    return {"package": package, "source": host.source_digest(files), "files": files, "numerics": store.NUMERICS,
            "platform": host.describe(), "fingerprint": reproduction.fingerprint()}


def differences(mine: dict, theirs: dict) -> list[str]:
    """What in a worker's :func:`identity` (``theirs``) differs from the client's (``mine``): empty
    when the worker runs the same arithmetic within the promise the two platforms allow."""
    from hnnbook import reproduction

    if not isinstance(theirs, dict) or set(theirs) != set(mine):
        return [f"its identity is not this code's ({str(theirs)[:80]!r})"]
    out = []
    if theirs["package"] != mine["package"]:
        out.append(f"hnnbook {theirs['package']} (here {mine['package']})")
    if theirs["source"] != mine["source"]:
        files = sorted(k for k in set(mine["files"]) | set(theirs["files"])
                       if mine["files"].get(k) != theirs["files"].get(k))
        out.append(f"source digest {theirs['source'][:12]} (here {mine['source'][:12]}; "
                   f"{len(files)} file(s) differ: {', '.join(files[:4])}{', ...' if len(files) > 4 else ''})")
    if theirs["numerics"] != mine["numerics"]:
        out.append(f"NUMERICS {theirs['numerics']} (here {mine['numerics']})")
    libs = {k: v for k, v in theirs["platform"].get("versions", {}).items() if mine["platform"]["versions"].get(k) != v}
    if libs:
        out.append("libraries " + ", ".join(f"{k} {v} (here {mine['platform']['versions'].get(k)})"
                                            for k, v in sorted(libs.items())))
    a, b = mine["fingerprint"], theirs["fingerprint"]
    bits, _ = host.bit_promise(a["platform"], b["platform"])
    if bits:
        digests = sorted(k for k in a if k not in ("platform", "histories") and a[k] != b.get(k))
        digests += ["histories"] if a["histories"] != b.get("histories") else []
        if digests:
            out.append(f"fingerprint differs in {', '.join(digests)} on a platform promised the same bits")
    else:
        import numpy as np

        rel = max(float(np.max(np.abs(np.subtract(b["histories"][k], a["histories"][k]))
                                / np.abs(a["histories"][k]))) for k in a["histories"])
        if not rel <= reproduction.ROUNDOFF_RTOL:
            out.append(f"fingerprint losses differ by {rel:.1e} relative, beyond round-off "
                       f"({reproduction.ROUNDOFF_RTOL:.0e}) for its platform")
    return out


def _settle(futures, timeout: float, *, first: bool = False):
    """``(done, pending)`` of ``futures`` after at most ``timeout`` seconds (all done, or with
    ``first`` the first one), never an exception for the time running out."""
    from distributed import wait as wait_for

    try:
        wait_for(list(futures), timeout=timeout, return_when="FIRST_COMPLETED" if first else "ALL_COMPLETED")
    except TimeoutError:
        pass
    done = {f for f in futures if f.status in ("finished", "error", "cancelled")}  # "lost" is recomputed
    return done, set(futures) - done


def prove(client, wait: float) -> list[str]:
    """The addresses of the workers that run this code's arithmetic (:func:`differences` empty),
    each proven by :func:`identity` run on it, within ``wait`` seconds (plus the time the
    fingerprint takes). A refused worker is one line on stderr.

    Raises:
        ClusterError: no worker passed (naming each and what differs).
    """
    import sys

    try:  # Dask's own check of the libraries it needs alike on the client, scheduler and workers
        client.get_versions(check=True)
    except Exception as e:
        detail = " ".join(str(e).split())
        raise ClusterError(f"Dask's version check refuses this cluster ({type(e).__name__}: {detail[:300]})") from None
    mine = identity()
    addresses = sorted(client.scheduler_info(n_workers=-1)["workers"])
    futures = {a: client.submit(identity, workers=[a], allow_other_workers=False, pure=False) for a in addresses}
    done, _ = _settle(futures.values(), wait + 60)
    proven, refused = [], []
    for a, fut in futures.items():
        if fut not in done or fut.status != "finished":
            why = [f"no proof within {wait + 60:g} s" if fut not in done else f"its proof failed ({fut.exception()!r})"]
            fut.cancel()
        else:
            why = differences(mine, fut.result())
        if why:
            refused.append(f"worker {a}: {'; '.join(why)}")
        else:
            proven.append(a)
    if not proven:
        raise ClusterError(f"refusing every worker, none runs this code's arithmetic: {' | '.join(refused)}")
    for line in refused:
        print(f"python -m hnnbook: refusing {line}; the others get the work", file=sys.stderr)
    return proven


def run_remote(job) -> tuple[str, float, bytes, bytes, str]:
    """Train ``job`` in a private store on whichever worker runs it; return the artifact's bytes
    (weights, and the sidecar with the worker's address and source digest) and the address, so a
    cluster needs no shared filesystem."""
    try:
        from distributed import get_worker
        where = get_worker().address
    except (ImportError, ValueError):
        where = "local"
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        job.run(root=Path(d), progress=False)
        path, _ = job.location(Path(d))
        meta = store.read_json(store.sidecar_path(path))
        meta["worker"] = {"address": where, "source": host.source_digest()}
        return job.label, time.perf_counter() - t0, path.read_bytes(), store.json_bytes(meta), where


def check_remote(job, weights: bytes, sidecar: bytes, where: str) -> None:
    """An artifact a worker returned is the one this client asked for: its sidecar parses, names
    the expected key and weights file, the weights' checksum is the sidecar's, and it carries this
    code's source digest.

    Raises:
        store.StoreError: one line naming the worker and what differs.
    """
    path, key = job.location()
    try:
        meta = json.loads(sidecar)
    except (json.JSONDecodeError, UnicodeDecodeError):
        meta = None
    if not isinstance(meta, dict):
        raise store.StoreError(path, f"worker {where} returned an unreadable sidecar for {job.label}")
    if meta.get("key") != key:
        raise store.StoreError(path, f"worker {where} returned {job.label} under key {str(meta.get('key'))[:12]}, "
                                     f"expected {key[:12]}: it runs other code or settings")
    if meta.get("weights") != path.name or meta.get("sha256") != hashlib.sha256(weights).hexdigest():
        raise store.StoreError(path, f"worker {where} returned weights for {job.label} that do not match "
                                     "their sidecar")
    source = (meta.get("worker") or {}).get("source") if isinstance(meta.get("worker"), dict) else None
    if source != host.source_digest():
        raise store.StoreError(path, f"worker {where} returned {job.label} trained by source {str(source)[:12]}, "
                                     f"not this code's {host.source_digest()[:12]}")


def train(todo: list, client, proven: list[str], wait: float):
    """Run ``todo`` on the ``proven`` workers of ``client`` (:func:`prove`), yielding
    ``(label, seconds)`` as each artifact is checked and written.

    Raises:
        ClusterError: no proven worker for ``wait`` seconds, or a task Dask gave up on.
    """
    proven = set(proven)
    futures = client.map(run_remote, todo, pure=False, workers=sorted(proven), allow_other_workers=False)
    job_of = {f.key: j for f, j in zip(futures, todo, strict=True)}
    pending, alone_since = set(futures), None
    while pending:
        done, pending = _settle(pending, min(wait, 5.0), first=True)
        for fut in done:
            if fut.status != "finished":
                raise ClusterError(f"{job_of[fut.key].label} failed on the cluster ({fut.exception()!r}); "
                                   f"{len(pending)} training(s) not done; those finished are stored")
            label, secs, weights, sidecar, where = fut.result()
            job = job_of[fut.key]
            check_remote(job, weights, sidecar, where)
            path, _ = job.location()
            with store.locked(path):
                if not job.done():  # another run may have stored it meanwhile; a bad pair is moved aside
                    store.set_aside(path, "replaced by a worker's training")
                    store.atomic_write_bytes(path, weights)
                    store.atomic_write_bytes(store.sidecar_path(path), sidecar)
            yield label, secs
        live = proven & set(client.scheduler_info(n_workers=-1)["workers"])
        alone_since = None if live else (alone_since or time.monotonic())
        if pending and alone_since is not None and time.monotonic() - alone_since > wait:
            raise ClusterError(f"no proven worker is left on the cluster (waited {wait:g} s); {len(pending)} "
                               "training(s) not done; those finished are stored, and a rerun resumes there")
