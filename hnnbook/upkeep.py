"""Looking after a store: which files are its own, what ``verify`` reports and what ``--prune`` removes.

Contract:
- The store owns only files named like its artifacts, its temporary files and its locks
  (:func:`owned`). Nothing else under a store is ever removed; ``verify`` names it as not the
  store's. What a repair moved aside (:data:`hnnbook.store.SET_ASIDE`) is named, never removed.
- ``verify`` (:func:`verify`, :func:`notes`) reads every file by shape before it uses it: a
  sidecar that is not a JSON object of the expected fields is a problem naming its path, never a
  crash.
- ``--prune`` is a plan first (:func:`prune_plan`): the store's own files no current experiment
  reads. It removes them only when each one is provably stale for *every* profile (no experiment
  under any profile would read it), or when told ``yes``; and it never prunes, even when told, a
  store that holds artifacts of the committed store ``data/`` (or copies of them) under a profile
  other than ``full``, whose experiments do not read them.
"""

from __future__ import annotations

import contextlib
import fcntl
import os
import re
from dataclasses import dataclass, field
from pathlib import Path

from hnnbook import config as C
from hnnbook import store
from hnnbook.experiments import registry, skeleton, trained

#: The names the store gives its files, relative to its root (anything else is not the store's).
_MODEL = re.compile(r"models/[a-z_]+/[a-z_]+-seed\d+-n\d+-[0-9a-f]{12}\.(pt|json)")
_RESULT = re.compile(r"results/[a-z_]+-[0-9a-f]{12}\.(npz|json)")
_TEMP = re.compile(r"(models/[a-z_]+|results)/\.(?P<target>[^/]+)\.[^./]+\.tmp")
_LOCK = re.compile(r"(models/[a-z_]+|results)/\.(?P<target>[^/]+)\.lock")
#: The committed studies the book reads beside its experiments (:mod:`hnnbook.studies`): the
#: store's, never an orphan (no experiment expects them), never removed.
_STUDY = re.compile(r"studies/[a-z_]+\.json")


def owned(path: Path, base: Path | None = None) -> str | None:
    """What the store's name for ``path`` says it is (``"artifact"``, ``"temporary"``,
    ``"lock"``, ``"set aside"``, ``"study"``), or None for a file that is not the store's."""
    try:
        rel = Path(path).relative_to(base or store.root()).as_posix()
    except ValueError:
        return None
    if rel.startswith(f"{store.SET_ASIDE}/"):
        return "set aside"
    for kind, pattern in (("artifact", _MODEL), ("artifact", _RESULT), ("temporary", _TEMP), ("lock", _LOCK),
                          ("study", _STUDY)):
        if pattern.fullmatch(rel):
            return kind
    return None


def _lock_free(target: Path) -> bool:
    lock = store.lock_path(target)
    if not lock.exists():
        return True
    with open(lock, "a") as f:
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            return False
        fcntl.flock(f, fcntl.LOCK_UN)
        return True


def leftovers(base: Path | None = None, *, locks: bool = False) -> list[Path]:
    """Temporary files of killed writers: the store's temp names whose artifact nobody is writing;
    with ``locks``, also the lock files nobody holds (removed only by an explicit ``--prune``:
    a run that deleted a lock file could race a run about to take it)."""
    base = base or store.root()
    out = []
    for p in sorted(base.glob("**/.*.tmp")) + (sorted(base.glob("**/.*.lock")) if locks else []):
        m = (_TEMP if p.suffix == ".tmp" else _LOCK).fullmatch(p.relative_to(base).as_posix())
        if m and _lock_free(p.with_name(m.group("target"))):
            out.append(p)
    return out


def clean_leftovers(base: Path | None = None) -> list[Path]:
    """Remove :func:`leftovers`; returns what was removed."""
    gone = leftovers(base)
    for p in gone:
        p.unlink(missing_ok=True)
    return gone


@contextlib.contextmanager
def _profile(name: str):
    old = os.environ.get("HNNBOOK_PROFILE")
    os.environ["HNNBOOK_PROFILE"] = name
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("HNNBOOK_PROFILE", None)
        else:
            os.environ["HNNBOOK_PROFILE"] = old


def wanted(root: Path, profile: str | None = None) -> set[Path]:
    """The files (payloads and sidecars) of every artifact the experiments read under ``profile``
    (default: the active one) in the store at ``root``."""
    with _profile(profile or C.profile()):
        return {q for *_, p, _ in registry.expected_artifacts(root=root) for q in (p, store.sidecar_path(p))}


def _artifacts(root: Path) -> list[Path]:
    return sorted(p for p in root.rglob("*") if p.is_file() and owned(p, root) == "artifact")


def orphans(root: Path | None = None) -> list[Path]:
    """Store files that no current experiment uses: artifacts (by the store's own names) that the
    active profile's experiments do not read, leftover temporary files of killed writers, and free
    lock files. Files the store did not name are never included."""
    root = root or store.root()
    if not root.exists():
        return []
    want = wanted(root)
    return sorted([p for p in _artifacts(root) if p not in want] + leftovers(root, locks=True))


@dataclass(frozen=True)
class PrunePlan:
    """What ``--prune`` would remove from ``root`` and whether it may.

    Attributes:
        files: the store's own files no experiment of the active profile reads (:func:`orphans`).
        read_elsewhere: those of ``files`` that another profile's experiments read, with the profiles.
        committed: the artifacts under ``root`` that the committed store ``data/`` holds too (same
            name, so the same key), when the active profile is not ``full`` (empty under ``full``).
    """

    root: Path
    files: tuple[Path, ...]
    read_elsewhere: dict = field(default_factory=dict)
    committed: tuple[Path, ...] = ()

    def refusal(self, yes: bool) -> str | None:
        """Why nothing may be removed (None: everything in ``files`` may)."""
        if self.committed:
            return (f"{self.root} holds {len(self.committed)} artifact(s) of the committed store data/ (e.g. "
                    f"{self.committed[0].relative_to(self.root)}); such a store is pruned only under "
                    f"HNNBOOK_PROFILE=full, never under {C.profile()!r}")
        if self.read_elsewhere and not yes:
            profiles = sorted({p for ps in self.read_elsewhere.values() for p in ps})
            return (f"{len(self.read_elsewhere)} of the {len(self.files)} file(s) are read by the experiments of "
                    f"profile {', '.join(profiles)}; add --yes to remove them all the same")
        return None


def prune_plan(root: Path | None = None) -> PrunePlan:
    """The plan of ``--prune`` for the store at ``root`` (see the module docstring)."""
    root = root or store.root()
    files = tuple(orphans(root))
    if not files:
        return PrunePlan(root, files)
    prof = C.profile()
    committed = () if prof == "full" or root.resolve() == store.COMMITTED.resolve() else tuple(
        p for p in _artifacts(root) if (store.COMMITTED / p.relative_to(root)).is_file())
    others = {name: wanted(root, name) for name in C.PROFILES if name != prof}
    elsewhere = {p: tuple(n for n, w in others.items() if p in w) for p in files}
    return PrunePlan(root, files, {p: ns for p, ns in elsewhere.items() if ns}, committed)


def verify(root: Path | None = None) -> list[str]:
    """Problems with the store: missing, corrupt, unloadable, inconsistent or stale artifacts, each
    with its file and reason (empty: all good). Leftover temporary files, artifacts of other
    configs, stray files and what a repair set aside are named as notes (:func:`notes`)."""
    root = root or store.root()
    problems = []
    for name, label, path, key in registry.expected_artifacts(root=root):
        check = trained.check_sidecar if path.suffix == ".pt" else skeleton.check_result
        why = store.problem(path, key, check)
        if why is not None:
            problems.append(f"{path}: {why} ({label}); regenerate with `python -m hnnbook reproduce {name}`")
    return problems


def notes(root: Path | None = None) -> list[str]:
    """What ``verify`` mentions without counting it a problem: what ``--prune`` would remove, files
    that are not the store's, what a repair set aside, models trained by an older kernel revision,
    results computed at an older inference revision and models a worker trained with other source
    code."""
    root = root or store.root()
    if not root.exists():
        return []
    out = []
    for p in orphans(root):
        what = {"temporary": "leftover of an interrupted write", "lock": "unused lock file"}.get(
            owned(p, root), "an artifact no current experiment uses")
        out.append(f"{p}: {what}; `python -m hnnbook reproduce --prune` lists it, and removes it when it may")
    files = sorted(p for p in root.rglob("*") if p.is_file())
    set_aside = [p for p in files if owned(p, root) == "set aside" and p.suffix == ".why"]
    out += [f"{p.with_suffix('')}: set aside by a repair ({p.read_text(errors='replace').strip()[:200]}); "
            "kept for you to look at, never removed by the store" for p in set_aside]
    out += [f"{p}: not the store's (its name is none the store gives); verify and --prune leave it alone"
            for p in files if owned(p, root) is None and not p.name.startswith(".probe.")]
    sidecars = [p for p in files if owned(p, root) == "artifact" and p.suffix == ".json"]
    models = [p for p in sidecars if p.relative_to(root).parts[0] == "models"]
    results = [p for p in sidecars if p.relative_to(root).parts[0] == "results"]
    return (out + trained.older_kernels(models) + skeleton.older_inference(results)
            + trained.other_sources(models))
