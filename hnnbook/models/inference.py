"""Inference fields without autograd or torch dispatch: the models' weights as NumPy arrays.

At the batch sizes of a rollout (1 to a few dozen states) every torch operation costs a few
microseconds of dispatch, which dominates the arithmetic; the same formulas in NumPy cost about
a microsecond each. :func:`fast` wraps any model in a dynamics with the same contract
(``vector_field(x) -> dx/dt`` on float64 torch tensors, ``separable``) evaluating the closed-form
field of :mod:`hnnbook.models.npkernels` (its passes, with ``np.tanh``: workspaces of
``tanh="numpy"``). Tests assert it equals the model's own field to round-off.
"""

from __future__ import annotations

import numpy as np
import torch

from hnnbook import kinds
from hnnbook.models import npkernels


def _params(seq) -> list[np.ndarray]:
    """The flat ``[W1, b1, W2, b2, ...]`` list of a ``Linear``/``Tanh`` stack, as NumPy copies."""
    return [p.detach().numpy().copy() for p in seq.parameters()]


def _sizes(params) -> tuple[int, ...]:
    return (params[0].shape[1], *(w.shape[0] for w in params[0::2]))


class FastField:
    """A model's vector field evaluated in NumPy (same contract as the model for integrators)."""

    def __init__(self, model):
        self.kind, self.dim, self.separable = model.kind, model.dim, model.separable
        nets = (model.kinetic, model.potential) if self.kind == "separable_hnn" else (model.net,)
        self._params = [_params(n) for n in nets]
        self._ws = [npkernels.Workspace(_sizes(p), tanh="numpy") for p in self._params]
        #: a second-order or Newtonian net's field is ``(p, f_θ(inputs(x)))`` (:mod:`hnnbook.models.second_order`)
        self._inputs = getattr(model, "inputs", None)

    def field_numpy(self, x: np.ndarray) -> np.ndarray:
        """The field at ``x``, shape ``(batch, 2*dim)`` (a new array)."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        if self.kind == "mlp":
            return npkernels.mlp_forward(self._params[0], x, self._ws[0]).copy()
        if self.kind == "hnn":
            return npkernels.hnn_forward(self._params[0], x, self.dim, self._ws[0])
        if self._inputs is not None:
            d, inputs = self.dim, np.ascontiguousarray(self._inputs(x, self.dim))
            return np.concatenate([x[:, d:], npkernels.mlp_forward(self._params[0], inputs, self._ws[0])], axis=1)
        (pt, pv), (wt, wv) = self._params, self._ws
        return npkernels.separable_forward(pt, pv, x, self.dim, wt, wv)

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(self.field_numpy(x.numpy()))


def fast(model):
    """The NumPy inference field of ``model`` where its kind has one
    (:attr:`hnnbook.kinds.Kind.numpy_field`: the MLP, the HNNs, the second-order and Newtonian
    nets), or the model itself (SympNets, LNN, a kind without a record), rolled out through torch."""
    kind = kinds.KINDS.get(getattr(model, "kind", None))
    return FastField(model) if kind is not None and kind.numpy_field else model
