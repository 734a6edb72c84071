"""Reference trajectories and central-difference derivative targets.

Contract: :func:`generate` is a pure function of a :class:`~hnnbook.config.DataConfig`:
the same config gives bit-identical arrays. Trajectories are split *by trajectory*
(never by pair) into train / validation / test.

Paper: §3.1 (100 ICs in U([-1,1]²) with H0 < 2; RK4 at dt = 1e-2 to T = 10, 1,001 points;
central differences, 999 pairs per trajectory; 70/15/15 -> 69,930 / 14,985 / 14,985 pairs).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import torch

from hnnbook import systems
from hnnbook.config import DataConfig
from hnnbook.integrators import RK4_METHOD, integrate

SPLITS = ("train", "val", "test")
#: What a model is trained to predict at each state (:meth:`Dataset.pairs`).
TARGETS = ("derivative", "step")


@dataclass(frozen=True, eq=False)
class Dataset:
    """Reference trajectories and their split.

    Attributes:
        config: the config that produced it.
        t: sample times, shape ``(n_steps + 1,)``.
        trajectories: RK4 states, shape ``(n_trajectories, n_steps + 1, 2*dim)``.
        split: trajectory indices per split name (``"train"``, ``"val"``, ``"test"``).
    """

    config: DataConfig
    t: np.ndarray
    trajectories: np.ndarray
    split: dict

    @property
    def system(self):
        return systems.get(self.config.system)

    def initial_conditions(self, which: str) -> torch.Tensor:
        """Initial states of one split, shape ``(n, 2*dim)``."""
        return torch.from_numpy(self.trajectories[self.split[which], 0].copy())

    def pairs(self, which: str, n_trajectories: int | None = None, *,
              target: str = "derivative") -> tuple[torch.Tensor, torch.Tensor]:
        """State / target pairs of one split.

        Args:
            which: ``"train"``, ``"val"`` or ``"test"``.
            n_trajectories: use only the first N trajectories of the split (the fixed,
                nested subsets of the sample-efficiency sweep); ``None``: all.
            target: ``"derivative"``: the central difference ``(x_{n+1} − x_{n−1}) / 2Δt``
                (paper eq. 2); ``"step"``: the forward difference ``(x_{n+1} − x_n) / Δt``, what a
                learned time-Δt map is trained on. Both at the same interior states
                ``x_1 .. x_{N−1}``, so every model sees the same inputs.

        Returns:
            ``(x, y)``, each of shape ``(n * (n_steps - 1), 2*dim)``, float64.
        """
        if which not in SPLITS:
            raise ValueError(f"which={which!r} is invalid: allowed one of {SPLITS}")
        if target not in TARGETS:
            raise ValueError(f"target={target!r} is invalid: allowed one of {TARGETS}")
        idx = self.split[which]
        if n_trajectories is not None:
            if not 1 <= n_trajectories <= len(idx):
                raise ValueError(f"n_trajectories={n_trajectories!r} is invalid: allowed 1..{len(idx)}")
            idx = idx[:n_trajectories]
        traj = self.trajectories[idx]
        if target == "step":
            x, dxdt = traj[:, 1:-1], (traj[:, 2:] - traj[:, 1:-1]) / self.config.dt
        else:
            x, dxdt = central_difference(traj, self.config.dt)
        d = x.shape[-1]
        return torch.from_numpy(x.reshape(-1, d).copy()), torch.from_numpy(dxdt.reshape(-1, d).copy())


def central_difference(traj: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Second-order central differences ``(x_{n+1} - x_{n-1}) / (2 dt)`` (paper eq. 2).

    Args:
        traj: states, shape ``(..., n_points, 2*dim)``.
        dt: sample spacing.

    Returns:
        ``(x, dxdt)``: interior states and their targets, shape ``(..., n_points - 2, 2*dim)``.
    """
    return traj[..., 1:-1, :], (traj[..., 2:, :] - traj[..., :-2, :]) / (2.0 * dt)


@functools.lru_cache(maxsize=8)
def generate(cfg: DataConfig) -> Dataset:
    """Sample initial conditions, integrate them with RK4 and split them (paper §3.1)."""
    system = systems.get(cfg.system)
    rng = np.random.default_rng(cfg.seed)
    x0 = system.sample_initial_conditions(cfg.n_trajectories, rng, cfg.ic)
    traj = integrate(system, torch.from_numpy(x0), dt=cfg.dt, n_steps=cfg.n_steps, method=RK4_METHOD).states
    traj = traj.transpose(0, 1).contiguous().numpy()
    perm = rng.permutation(cfg.n_trajectories)
    n_train, n_val, _ = cfg.split_counts
    split = {"train": perm[:n_train], "val": perm[n_train:n_train + n_val], "test": perm[n_train + n_val:]}
    for a in split.values():
        a.setflags(write=False)
    traj.setflags(write=False)
    t = np.arange(cfg.n_steps + 1) * cfg.dt
    return Dataset(config=cfg, t=t, trajectories=traj, split=split)
