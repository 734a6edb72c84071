"""Inference fields without autograd or torch dispatch: the models' weights as NumPy arrays.

At the batch sizes of a rollout (1 to a few dozen states) every torch operation costs a few
microseconds of dispatch, which dominates the arithmetic; the same formulas in NumPy cost about
a microsecond each. :func:`fast` wraps any model in a dynamics with the same contract
(``vector_field(x) -> dx/dt`` on float64 torch tensors, ``separable``) evaluating the closed-form
field of :mod:`hnnbook.models.kernels` in NumPy. Tests assert it equals the model's own field to
round-off.
"""

from __future__ import annotations

import numpy as np
import torch


def _layers(seq) -> list[tuple[np.ndarray, np.ndarray]]:
    lins = [m for m in seq if isinstance(m, torch.nn.Linear)]
    return [(m.weight.detach().numpy().copy(), m.bias.detach().numpy().copy()) for m in lins]


def _grad(layers, x: np.ndarray) -> np.ndarray:
    """∇N(x) of a scalar tanh network by the explicit reverse pass."""
    hs = []
    h = x
    for w, b in layers[:-1]:
        h = np.tanh(h @ w.T + b)
        hs.append(h)
    a = layers[-1][0]
    for (w, _), h in zip(reversed(layers[:-1]), reversed(hs)):
        a = (a * (1.0 - h * h)) @ w
    return a


def _forward(layers, x: np.ndarray) -> np.ndarray:
    h = x
    for w, b in layers[:-1]:
        h = np.tanh(h @ w.T + b)
    w, b = layers[-1]
    return h @ w.T + b


class FastField:
    """A model's vector field evaluated in NumPy (same contract as the model for integrators)."""

    def __init__(self, model):
        self.kind, self.dim, self.separable = model.kind, model.dim, model.separable
        if self.kind == "separable_hnn":
            self._t, self._v = _layers(model.kinetic), _layers(model.potential)
        else:
            self._net = _layers(model.net)

    def field_numpy(self, x: np.ndarray) -> np.ndarray:
        d = self.dim
        if self.kind == "mlp":
            return _forward(self._net, x)
        if self.kind == "hnn":
            g = _grad(self._net, x)
            return np.concatenate([g[:, d:], -g[:, :d]], axis=1)
        return np.concatenate([_grad(self._t, x[:, d:]), -_grad(self._v, x[:, :d])], axis=1)

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(self.field_numpy(x.numpy()))


def fast(model) -> FastField:
    """The NumPy inference field of ``model``."""
    return FastField(model)
