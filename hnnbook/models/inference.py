"""Inference fields without autograd or torch dispatch: the models' weights as NumPy arrays.

At the batch sizes of a rollout (1 to a few dozen states) every torch operation costs a few
microseconds of dispatch, which dominates the arithmetic; the same formulas in NumPy cost about
a microsecond each. :func:`fast` wraps any model in a dynamics with the same contract
(``vector_field(x) -> dx/dt`` on float64 torch tensors, ``separable``) evaluating the closed-form
field of :mod:`hnnbook.models.npkernels` (its passes). Tests assert it equals the model's own field
to round-off.

The field has a revision, recorded in every evaluated result's sidecar (``inference_revision``),
as a training kernel has one (:func:`hnnbook.models.kernel_revision`): a rewrite that moves only
round-off gets a new revision, not a new key, so nothing stored is evaluated again for it.

- Revision 1 evaluated the hidden layers' ``tanh`` by ``np.tanh``.
- Revision 2 built it from NumPy's ``exp`` as the training kernels then did (``1 - 2 / (exp(2z) +
  1)``, within 4e-16 of it). NumPy's float64 ``tanh`` is vectorised only with AVX-512; without it,
  an RK4 step of 1,000 states through the pendulum ladder's fields is 1.7-2.0x faster
  (``benchmarks/speed/fields.py``).
- Revision 3 (:data:`REVISION`) evaluates the same formula in one compiled pass with its own
  ``exp`` (:mod:`hnnbook.models.nptanh`), as the training kernels now do: NumPy's float64 ``exp``
  is scalar without AVX-512 too, and this one gives the same bits on every CPU.

A computation runs at :data:`REVISION` unless :func:`at_revision` says otherwise: ``verify
--reevaluate`` evaluates each stored result at the revision that computed it, so its bits stay
checkable.
"""

from __future__ import annotations

import numpy as np
import torch

from hnnbook import kinds
from hnnbook.models import npkernels
from hnnbook.models.revisions import Revisions

#: The inference field's revisions, each still runnable (see the module's docstring): how each
#: evaluates a hidden layer's ``tanh`` (:data:`hnnbook.models.npkernels.TANH`).
FIELD = Revisions("inference_revision", {1: "numpy", 2: "exp", 3: "compiled"}, 3)
#: The current revision.
REVISION = FIELD.latest
#: The revision a field built now evaluates at: :data:`REVISION`, or :func:`at_revision`'s.
current_revision = FIELD.current
#: ``value`` when it names a revision; else a ``ValueError`` naming them.
check_revision = FIELD.check
#: The revision a result's sidecar records (``inference_revision``; 1 where it has none).
stored_revision = FIELD.stored
#: Inside the block, fields are built at the given revision (to evaluate a stored result again as
#: it was computed).
at_revision = FIELD.at


def _params(seq) -> list[np.ndarray]:
    """The flat ``[W1, b1, W2, b2, ...]`` list of a ``Linear``/``Tanh`` stack, as NumPy copies."""
    return [p.detach().numpy().copy() for p in seq.parameters()]


def _sizes(params) -> tuple[int, ...]:
    return (params[0].shape[1], *(w.shape[0] for w in params[0::2]))


class FastField:
    """A model's vector field evaluated in NumPy (same contract as the model for integrators)."""

    def __init__(self, model, revision: int | None = None):
        self.kind, self.dim, self.separable = model.kind, model.dim, model.separable
        #: the revision it evaluates at (default: :func:`current_revision`)
        self.revision = check_revision(current_revision() if revision is None else revision)
        nets = (model.kinetic, model.potential) if self.kind == "separable_hnn" else (model.net,)
        self._params = [_params(n) for n in nets]
        tanh = FIELD.way(self.revision)
        self._ws = [npkernels.Workspace(_sizes(p), tanh=tanh) for p in self._params]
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
