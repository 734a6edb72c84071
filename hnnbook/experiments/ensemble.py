"""What an ensemble of experiments shares: every member (one draw of the data, or one engine)
trained through the store and scored on its test orbits and on a large fresh set of initial
conditions within its training energies (:func:`member_jobs` and :func:`score_members`, each of the members
an ensemble's module lists). The ensembles themselves are
:mod:`hnnbook.experiments.data_draws` and :mod:`hnnbook.experiments.roundoff`.
"""

from __future__ import annotations

import numpy as np
import torch

from hnnbook import config as C
from hnnbook import metrics
from hnnbook.data import generate
from hnnbook.experiments.skeleton import HeldOut, by_kind_seed, fit_mse, pad_seeds, rollout
from hnnbook.experiments.trained import Job, experiment_jobs


def fresh_set(n: int, seed: int, data_cfg: C.DataConfig, train_range: tuple[float, float]) -> torch.Tensor:
    """``n`` initial conditions from ``data_cfg``'s distribution (generator seed ``seed``), the
    first of a larger pool whose H0 lies within ``train_range``.

    Raises:
        ValueError: the pool holds too few in range, naming how many it found.
    """
    system = generate(data_cfg).system
    pool = system.sample_initial_conditions(4 * n, np.random.default_rng(seed), data_cfg.ic)
    h0 = system.hamiltonian(torch.from_numpy(pool)).numpy()
    keep = pool[(h0 >= train_range[0]) & (h0 <= train_range[1])]
    if len(keep) < n:
        raise ValueError(f"DrawsConfig.fresh={n} is invalid here: only {len(keep)} of {len(pool)} fresh "
                         f"initial conditions lie in the training energy range {train_range}")
    return torch.from_numpy(np.ascontiguousarray(keep[:n]))


#: What :func:`score_member` returns per member, stacked by :func:`score_members` along the first axis.
FIELDS = ("h0_test", "train_h0", "in_range", "test_drift", "test_mse", "test_diverged", "fresh_drift", "fresh_mse",
          "fresh_diverged", "fresh_h0", "val_mse", "fit_test_mse")
#: The seed axis of the fresh-set arrays :func:`score_members` stacks: (members, kinds, seeds, ...).
FRESH_AXIS = 2
#: What it adds on a system with angular momentum: ``test_dL (M, S, N, H)`` and ``fresh_dL (M, S, H)``.
ANGULAR = ("test_dL", "fresh_dL")


def score_member(exp: C.ExperimentConfig, by: dict, fresh_cfg: C.DrawsConfig) -> dict:
    """Every model of one member of an ensemble (one draw of the data, one engine) scored on its
    test orbits and on its fresh set (:func:`fresh_set`); ``by``: its trained models by (kind, seed)."""
    ts = HeldOut.of(exp)
    data = ts.data
    h_train = data.system.hamiltonian(data.initial_conditions("train")).numpy()
    lo, hi = float(h_train.min()), float(h_train.max())
    h0 = ts.energy(ts.ref[0])
    x_f = fresh_set(fresh_cfg.fresh, fresh_cfg.fresh_seed, exp.data, (lo, hi))
    fresh = HeldOut(data=data, system=data.system, dt=ts.dt, x0=x_f, idx=ts.idx,
                    ref=rollout(data.system, x_f, exp.t_max, ts.dt))
    x_te, y_te = data.pairs("test")
    angular = hasattr(data.system, "angular_momentum")
    per = {n: [] for n in ("td", "tm", "tv", "fd", "fm", "fv", "val", "fit", "tL", "fL")}
    for m in exp.models:
        models = [by[m.kind, s].model for s in exp.seeds]
        test, runs = ts.score_seeds(models)
        per["td"].append(test["drift"])
        per["tm"].append(test["mse"])
        per["tv"].append(test["diverged"])
        f, fruns = fresh.score_fresh(models)
        per["fd"].append(metrics.nanmean(f["drift"], 1))
        per["fm"].append(metrics.nanmean(f["mse"], 1))
        per["fv"].append(np.isfinite(f["diverged"]).sum(1))
        per["val"].append([by[m.kind, s].best_val for s in exp.seeds])
        per["fit"].append(fit_mse(models, x_te, y_te))
        if angular:
            per["tL"].append([ts.angular_drift(r) for r in runs])
            per["fL"].append(pad_seeds([metrics.nanmean(fresh.angular_drift(r), 0) for r in fruns], len(models)))
        del runs, fruns
    fh0 = fresh.energy(fresh.ref[0])
    got = (h0, [lo, hi], (h0 >= lo) & (h0 <= hi), per["td"], per["tm"], per["tv"], per["fd"], per["fm"], per["fv"],
           [fh0.min(), fh0.max()], per["val"], per["fit"])
    out = {k: np.asarray(v) for k, v in zip(FIELDS, got, strict=True)}
    return out | (dict(zip(ANGULAR, (np.asarray(per["tL"]), np.asarray(per["fL"])), strict=True)) if angular else {})


def member_jobs(members: dict) -> list[Job]:
    """Every member's trainings (``members``: label -> experiment config), member by member."""
    return [j for e in members.values() for j in experiment_jobs(e)]


def score_members(cfg, members: dict, label: str, trained: dict) -> dict:
    """Every member (``members``: label -> experiment config) scored by :func:`score_member` on its
    test orbits and a fresh set (``cfg.fresh``, ``cfg.fresh_seed``); ``trained``: the models of
    :func:`member_jobs`. Arrays stacked over members, their labels under ``label``."""
    scored = [score_member(e, by_kind_seed({j: trained[j] for j in experiment_jobs(e)}), cfg) for e in members.values()]
    exp = next(iter(members.values()))
    arrays = {k: np.stack([m[k] for m in scored]) for k in scored[0]}
    return arrays | {label: np.array(list(members)), "horizons": np.array(exp.horizons),
                     "kinds": np.array([m.kind for m in exp.models])}
