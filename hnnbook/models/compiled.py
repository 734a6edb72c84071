"""Compiled inference (Numba): a learned field as machine code, and its fused RK4 step.

At the paper's compute-cost protocol (one trajectory, batch 1) a learned field is a few
thousand multiply-adds, so what a step costs is the interpreter and the dispatch of each tensor
or array operation around them: the plain PyTorch MLP + RK4 step is ~40 operations of a few
microseconds each. Here the field (the same closed-form MLP forward / HNN reverse pass as
:mod:`hnnbook.models.inference`) and the RK4 stages are compiled together, so a step is one call.
The step is :func:`hnnbook.integrators.fused.rk4_of` (RK4's arithmetic, unchanged: tests assert
it equals :class:`hnnbook.integrators.RK4` on the model's field to round-off); it is used by the
compute-cost chapter, not by the book's rollouts.

Numba compiles on first use: the fields are cached on disk next to this module, the two RK4
steps (closures over their field) are compiled once per process (about a second).
"""

from __future__ import annotations

import numpy as np
import torch
from numba import njit

from hnnbook.integrators.fused import rk4_of


@njit(cache=True)
def _mlp_field(ws, bs, x, d):
    h = x
    n = len(ws)
    for l in range(n - 1):
        h = np.tanh(h @ ws[l].T + bs[l])
    return h @ ws[n - 1].T + bs[n - 1]


@njit(cache=True)
def _hnn_field(ws, bs, x, d):
    n = len(ws)
    hs = [x]
    h = x
    for l in range(n - 1):
        h = np.tanh(h @ ws[l].T + bs[l])
        hs.append(h)
    a = np.ascontiguousarray(ws[n - 1])  # ∂Ĥ/∂h_L = w_{L+1}, shape (1, width)
    for l in range(n - 2, -1, -1):
        h = hs[l + 1]
        a = (a * (1.0 - h * h)) @ ws[l]
    out = np.empty_like(x)
    out[:, :d] = a[:, d:]
    out[:, d:] = -a[:, :d]
    return out


_RK4 = {"mlp": rk4_of(_mlp_field), "hnn": rk4_of(_hnn_field)}


class CompiledField:
    """A trained MLP or HNN's field and fused RK4 step, compiled; NumPy float64 in and out."""

    def __init__(self, model):
        if model.kind not in ("mlp", "hnn"):
            raise ValueError(f"model.kind={model.kind!r} is invalid here: allowed 'mlp' or 'hnn'")
        lins = [m for m in model.net if isinstance(m, torch.nn.Linear)]
        self.kind, self.dim, self.separable = model.kind, model.dim, model.separable
        self._ws = tuple(np.ascontiguousarray(m.weight.detach().numpy(), dtype=np.float64) for m in lins)
        self._bs = tuple(np.ascontiguousarray(m.bias.detach().numpy(), dtype=np.float64) for m in lins)
        self._field = _mlp_field if model.kind == "mlp" else _hnn_field
        self._rk4 = _RK4[model.kind]

    def field_numpy(self, x: np.ndarray) -> np.ndarray:
        """The model's vector field at ``x``, shape ``(batch, 2*dim)``."""
        return self._field(self._ws, self._bs, np.ascontiguousarray(x, dtype=np.float64), self.dim)

    def rk4_step(self, x, dt: float) -> np.ndarray:
        """One classical RK4 step of the model's field (a torch tensor or array in, an array out)."""
        return self._rk4(self._ws, self._bs, np.ascontiguousarray(x, dtype=np.float64), float(dt), self.dim)


def compiled(model) -> CompiledField:
    """The compiled field and RK4 step of an MLP or HNN."""
    return CompiledField(model)
