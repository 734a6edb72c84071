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
- Revision 3 evaluates the same formula in one compiled pass with its own ``exp``
  (:mod:`hnnbook.models.nptanh`), as the training kernels now do: NumPy's float64 ``exp`` is
  scalar without AVX-512 too, and this one gives the same bits on every CPU.
- Revision 4 (:data:`REVISION`) rolls the SympNets' learned maps out through their NumPy training
  kernels' map (:class:`FastMap`) instead of torch: at the 15 test orbits a step of torch's map is
  dispatch, 7-8x the G-SympNet's NumPy map and 35-55x the LA-SympNet's compiled one (AMD EPYC,
  AVX2, both cores busy; ``benchmarks/speed/README.md``). The fields of the other kinds are
  revision 3's, bit for bit.

A computation runs at :data:`REVISION` unless :func:`at_revision` says otherwise: ``verify
--reevaluate`` evaluates each stored result at the revision that computed it, so its bits stay
checkable.

:func:`stack` evaluates several models' small batches (a run's seeds on the 15 test orbits) as
one :class:`StackedField`, at any revision, with each model's bits: not a revision, since
nothing it computes differs, only the number of calls it takes.
"""

from __future__ import annotations

import numpy as np
import torch

from hnnbook import kinds
from hnnbook.models import npkernels, nptanh
from hnnbook.models.revisions import Revisions

#: The inference field's revisions, each still runnable (see the module's docstring): how each
#: evaluates a hidden layer's ``tanh`` (:data:`hnnbook.models.npkernels.TANH`).
FIELD = Revisions("inference_revision", {1: "numpy", 2: "exp", 3: "compiled", 4: "compiled"}, 4)
#: The first revision that rolls the SympNets' maps out through :class:`FastMap`.
MAPS_IN_NUMPY = 4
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


#: The most rows per model at which :func:`stack` is used for a rollout: below it a field
#: evaluation costs its calls more than its arithmetic, so evaluating several models' small
#: batches in one pass divides that cost among them; at a fresh set's 1,000 rows the products
#: dominate and stacking saves nothing (``benchmarks/speed/stacked.py``).
STACK_ROWS = 64


class _Net:
    """One network of several models stacked: weights ``W[l]`` of shape ``(S, out, in)``; biases,
    and the output row of a scalar network, repeated row by row for a batch of ``N`` rows a
    model (:meth:`rows`), so that every elementwise pass runs on the whole stacked batch."""

    def __init__(self, params: list[list[np.ndarray]]):
        self.W = [np.stack([p[i] for p in params]) for i in range(0, len(params[0]), 2)]
        self._b = [np.stack([p[i] for p in params]) for i in range(1, len(params[0]), 2)]
        self._rows: dict[int, tuple] = {}

    def rows(self, N: int) -> tuple[list[np.ndarray], np.ndarray, dict]:
        """For ``N`` rows a model: the biases ``(S·N, out)``, the last layer's weight row
        ``(S·N, width)`` (a scalar network's ``∂N/∂h_L``) and the buffers of a pass."""
        if N not in self._rows:
            rep = [np.repeat(b, N, axis=0) for b in self._b]
            S = self.W[0].shape[0]
            buf = {"h": [np.empty((S * N, w.shape[1])) for w in self.W[:-1]],
                   "s": [np.empty((S * N, w.shape[1])) for w in self.W[:-1]],
                   "a": [np.empty((S * N, w.shape[2])) for w in self.W[:-1]]}
            self._rows[N] = rep, np.repeat(self.W[-1][:, :1, :], N, axis=0).reshape(S * N, -1), buf
        return self._rows[N]


def _product(x: np.ndarray, W: np.ndarray, out: np.ndarray, transposed: bool) -> None:
    """``out = x_s W_sᵀ`` (or ``x_s W_s``) for each model ``s``: rows ``s·N ... (s+1)·N`` of ``x``
    and ``out`` (2-D), one BLAS call per model at its own shape, as :class:`FastField`'s ``np.dot``."""
    S = W.shape[0]
    np.matmul(x.reshape(S, -1, x.shape[1]), W.transpose(0, 2, 1) if transposed else W,
              out=out.reshape(S, -1, out.shape[1]))


def _bias_tanh(z: np.ndarray, b: np.ndarray, way: str) -> None:
    """``z = tanh(z + b)`` in place, ``b`` of ``z``'s shape, by ``way``
    (:data:`hnnbook.models.npkernels.TANH`): the operations of :func:`npkernels._hidden`, in its order."""
    np.add(z, b, out=z)
    if way == "compiled":
        nptanh.tanh_(z)
    elif way == "exp":
        np.multiply(z, 2.0, out=z)
        np.exp(z, out=z)
        npkernels._tanh_from_exp(z)
    else:
        np.tanh(z, out=z)


def _hidden(net: _Net, x: np.ndarray, N: int, way: str) -> list[np.ndarray]:
    b, _, buf = net.rows(N)
    hs = [x]
    for l, h in enumerate(buf["h"]):
        _product(hs[-1], net.W[l], h, True)
        _bias_tanh(h, b[l], way)
        hs.append(h)
    return hs


def _mlp(net: _Net, x: np.ndarray, N: int, way: str) -> np.ndarray:
    out = np.empty((x.shape[0], net.W[-1].shape[1]))
    _product(_hidden(net, x, N, way)[-1], net.W[-1], out, True)
    np.add(out, net.rows(N)[0][-1], out=out)
    return out


def _gradient(net: _Net, x: np.ndarray, N: int, way: str) -> np.ndarray:
    """``∇N(x)`` of a scalar network: :func:`npkernels.grad_pass`'s operations (a buffer)."""
    hs = _hidden(net, x, N, way)
    _, a, buf = net.rows(N)
    for l in range(len(hs) - 1, 0, -1):
        npkernels._s(hs[l], a, buf["s"][l - 1])
        _product(buf["s"][l - 1], net.W[l - 1], buf["a"][l - 1], False)
        a = buf["a"][l - 1]
    return a


class StackedField:
    """The NumPy fields of ``S`` models of one kind and shape as one dynamics, for rolling out a
    small batch under each: ``x`` holds the models' batches one after another (``(S·N, 2d)``,
    model ``s`` in rows ``s·N`` to ``(s+1)·N``), and each model's rows get the bits
    :class:`FastField` gives them alone. Each product is one BLAS call per model at the model's
    own shape (``np.matmul`` over the stacked weights); every other operation is elementwise,
    the same IEEE operations in the same order; the RK4 stages around it are elementwise too.
    A test holds it to :class:`FastField` bit for bit, kind by kind and revision by revision.
    Build one with :func:`stack`."""

    def __init__(self, fields: list[FastField]):
        f = fields[0]
        self.kind, self.dim, self.separable, self.revision = f.kind, f.dim, f.separable, f.revision
        self.n = len(fields)
        self._way = FIELD.way(self.revision)
        self._nets = [_Net([g._params[i] for g in fields]) for i in range(len(f._params))]
        self._inputs = f._inputs

    def field_numpy(self, x: np.ndarray) -> np.ndarray:
        """The field at ``x``, shape ``(S·N, 2*dim)`` (a new array)."""
        x = np.ascontiguousarray(x, dtype=np.float64)
        N, d, way = x.shape[0] // self.n, self.dim, self._way
        if self.kind == "mlp":
            return _mlp(self._nets[0], x, N, way)
        if self.kind == "hnn":
            return npkernels.apply_j(_gradient(self._nets[0], x, N, way), d)
        if self._inputs is not None:
            inputs = np.ascontiguousarray(self._inputs(x, d))
            return np.concatenate([x[:, d:], _mlp(self._nets[0], inputs, N, way)], axis=1)
        g_t = _gradient(self._nets[0], np.ascontiguousarray(x[:, d:]), N, way)
        g_v = _gradient(self._nets[1], np.ascontiguousarray(x[:, :d]), N, way)
        return np.concatenate([g_t, -g_v], axis=1)

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(self.field_numpy(x.numpy()))


def stack(model_list) -> StackedField | None:
    """The :class:`StackedField` of the models ``model_list``, or None where it has one model, or
    where they are not all modules of one kind with a NumPy field and of one shape."""
    if len(model_list) < 2 or not all(isinstance(m, torch.nn.Module) for m in model_list):
        return None
    kind = getattr(model_list[0], "kind", None)
    if any(getattr(m, "kind", None) != kind for m in model_list) or not getattr(kinds.KINDS.get(kind), "numpy_field", False):
        return None
    fields = [FastField(m) for m in model_list]
    shapes = [[p.shape for p in ps] for ps in fields[0]._params]
    if any([[p.shape for p in ps] for ps in f._params] != shapes for f in fields):
        return None
    return StackedField(fields)


def together(model_list, x0: torch.Tensor, *, dt: float, n_steps: int, method):
    """Each model's rollout from ``x0`` (``integrate``'s ``states``, as NumPy), all rolled out as one
    batch through their :class:`StackedField`, and the evaluations per step; None where the batch
    is larger than :data:`STACK_ROWS`, the method does not step each row by itself
    (``rows_independent``) or the models do not :func:`stack`. Each rollout has the bits it has alone."""
    from hnnbook import integrators

    field = stack(model_list) if method.rows_independent and len(x0) <= STACK_ROWS else None
    if field is None:
        return None
    sol = integrators.integrate(field, x0.repeat(field.n, 1), dt=dt, n_steps=n_steps, method=method)
    states, N = sol.states.numpy(), len(x0)
    return [np.ascontiguousarray(states[:, s * N:(s + 1) * N]) for s in range(field.n)], sol.evals_per_step


class FastMap:
    """A learned map Φ̂ by its NumPy training kernel's map (the model's ``numpy_map()``: the
    SympNets', :mod:`hnnbook.models.npsympnet` and :mod:`hnnbook.models.nplasympnet`), the model's
    ``flow_map`` to round-off, with its contract (``flow_map``, ``is_map``, ``dt``) for ``integrate``
    and ``LEARNED_MAP``."""

    is_map = True
    separable = False

    def __init__(self, model):
        self.kind, self.dim, self.dt = model.kind, model.dim, model.dt
        self._map = model.numpy_map()

    def flow_map(self, x: torch.Tensor) -> torch.Tensor:
        return torch.from_numpy(self._map(np.ascontiguousarray(x.numpy())))


def fast(model):
    """The NumPy inference field of ``model`` where its kind has one
    (:attr:`hnnbook.kinds.Kind.numpy_field`: the MLP, the HNNs, the second-order and Newtonian
    nets), a SympNet's :class:`FastMap` from revision :data:`MAPS_IN_NUMPY` on, or the model
    itself (the LNN, a SympNet at an earlier revision, a kind without a record), rolled out through torch."""
    kind = kinds.KINDS.get(getattr(model, "kind", None))
    if kind is not None and kind.numpy_field:
        return FastField(model)
    if kind is not None and kind.numpy_map and current_revision() >= MAPS_IN_NUMPY:
        return FastMap(model)
    return model
