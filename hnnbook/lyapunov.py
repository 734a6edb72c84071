"""The maximal Lyapunov exponent of a true system along an orbit: chaos measured, not asserted.

Two-trajectory renormalisation (Benettin et al.): a companion starts ``d0`` away from the orbit
in a random direction; both are stepped by RK4 on the true field, and every ``renorm`` time
units the separation's growth is logged and the companion is pulled back to distance ``d0``
along the current separation. The exponent is the mean log growth rate,

    λ(T) = (1/T) Σ_k ln(|δ_k| / d0),

an estimate that converges as T grows: for a chaotic orbit to the positive exponent, for a
regular one to zero like ln(T)/T. :func:`max_lyapunov` reports λ at T and at T/2, the check of
convergence; :func:`chaotic` is the book's classification of an orbit (its thresholds are ours,
not the paper's, and stated where used).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch

from hnnbook.integrators import RK4_METHOD


@dataclass(frozen=True)
class Lyapunov:
    """Per orbit: ``exponent`` λ(T) and ``half`` λ(T/2), both ``(N,)``, over ``t_max`` = T."""

    exponent: np.ndarray
    half: np.ndarray
    t_max: float

    def chaotic(self, floor: float = 0.02, drift: float = 0.25) -> np.ndarray:
        """Chaotic orbits: λ(T) above ``floor`` and converged, ``|λ(T) − λ(T/2)| <= drift λ(T)``
        (a regular orbit's estimate halves from T/2 to T; a chaotic one's settles)."""
        return (self.exponent > floor) & (np.abs(self.exponent - self.half) <= drift * self.exponent)


def max_lyapunov(system, x0: torch.Tensor, *, t_max: float = 1000.0, dt: float = 1e-2, renorm: float = 1.0,
                 d0: float = 1e-8, seed: int = 0) -> Lyapunov:
    """The maximal Lyapunov exponent of ``system`` along each orbit from ``x0 (N, 2*dim)``.

    Args:
        t_max: length of the orbit T; λ(T/2) comes from the same run.
        dt: the RK4 step (the book's 10⁻²).
        renorm: time between renormalisations (a multiple of ``dt``).
        d0: the separation kept after each renormalisation.
        seed: seeds the companions' random directions.
    """
    steps = int(round(renorm / dt))
    n_renorm = int(round(t_max / renorm))
    if n_renorm < 2 or abs(steps * dt - renorm) > 1e-9:
        raise ValueError(f"renorm={renorm!r} is invalid: allowed a multiple of dt={dt} with t_max/renorm >= 2")
    x = x0.to(torch.float64).clone()
    n = x.shape[0]
    d = torch.from_numpy(np.random.default_rng(seed).normal(size=tuple(x.shape)))
    z = torch.cat([x, x + d0 * d / d.norm(dim=-1, keepdim=True)])  # orbits and companions, one batch
    logs = np.zeros((n_renorm, n))
    f = system.vector_field
    for k in range(n_renorm):
        for _ in range(steps):
            z, _ = RK4_METHOD.step(f, z, dt)
        sep = z[n:] - z[:n]
        dist = sep.norm(dim=-1, keepdim=True)
        logs[k] = np.log(dist.squeeze(-1).numpy() / d0)
        z = torch.cat([z[:n], z[:n] + sep * (d0 / dist)])
    half = n_renorm // 2
    return Lyapunov(exponent=logs.sum(0) / (n_renorm * renorm), half=logs[:half].sum(0) / (half * renorm),
                    t_max=float(t_max))
