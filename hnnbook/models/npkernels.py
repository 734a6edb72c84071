"""The closed-form loss gradients of :mod:`hnnbook.models.kernels` in NumPy: the CPU training path.

The arithmetic is that of :mod:`hnnbook.models.kernels` (same notation, same passes), with three
changes that ``benchmarks/speed/routes.py`` measures against the torch kernels and the plain reference:

- the matrix products go to NumPy's OpenBLAS (``np.dot`` into preallocated buffers), which on
  this project's AMD EPYC runs a 512 x 64 x 64 float64 product in ~97 µs against ~110-125 µs
  for torch's MKL, and the twelve such products are most of an HNN step;
- ``tanh(z) = 1 - 2 / (exp(2z) + 1)`` in one compiled pass with its own ``exp``
  (:mod:`hnnbook.models.nptanh`, absolute error <= 4.5e-16, the same bits on every CPU; kernel
  revision 1 took NumPy's ``exp``, :data:`KERNEL`);
- the elementwise work between products is fused into single passes compiled by Numba
  (``njit``, no fastmath: IEEE arithmetic in the order written), into buffers reused across
  steps (:class:`Workspace`), so a step allocates nothing; ``1 - h²`` is recomputed from ``h``
  wherever a pass needs it instead of being stored, since these passes are bound by memory
  traffic, not arithmetic (``benchmarks/speed/anatomy.py``), and the same expression gives the same bits.

Parameters are the views of one flat float64 array in ``nn.Sequential`` layer order
``[W1, b1, W2, b2, ...]`` (``W`` of shape ``(out, in)``), as in :mod:`hnnbook.models.kernels`.
Tests assert every gradient here equals autograd's to round-off.
"""

from __future__ import annotations

import numba
import numpy as np

from hnnbook.models import nptanh
from hnnbook.models.revisions import Revisions

#: How every NumPy kernel's fused pass is compiled (this module's, :mod:`npsympnet`'s, :mod:`nplasympnet`'s and
#: :mod:`nplnn`'s): cached, no fastmath (IEEE arithmetic in the order written), and
#: ``error_model="numpy"``: a division by zero gives inf/nan as in NumPy instead of raising, which
#: is also what lets LLVM vectorise the loops that divide (Adam, tanh).
jit = numba.njit(cache=True, nogil=True, error_model="numpy")
_jit = jit


@_jit
def _add_row(z, b):
    """``z += b`` (``b`` broadcast along rows)."""
    for i in range(z.shape[0]):
        for j in range(z.shape[1]):
            z[i, j] += b[j]


@_jit
def _add_row_double(z, b):
    """``z = 2 (z + b)`` (``b`` broadcast along rows): the argument of ``exp`` in :func:`_tanh_from_exp`."""
    for i in range(z.shape[0]):
        for j in range(z.shape[1]):
            z[i, j] = 2.0 * (z[i, j] + b[j])


@_jit
def _tanh_from_exp(e):
    """``e = exp(2z)`` -> ``tanh(z) = 1 - 2 / (e + 1)`` in place (absolute error <= 4e-16;
    ``e = inf`` gives 1 and ``e = 0`` gives -1)."""
    for i in range(e.shape[0]):
        for j in range(e.shape[1]):
            e[i, j] = 1.0 - 2.0 / (e[i, j] + 1.0)


@_jit
def _s(h, a, s):
    """``s = a ⊙ (1 - h²)`` (``a`` of one row is broadcast)."""
    one = a.shape[0] == 1
    for i in range(h.shape[0]):
        r = 0 if one else i
        for j in range(h.shape[1]):
            s[i, j] = a[r, j] * (1.0 - h[i, j] * h[i, j])


@_jit
def _dh_and_da(dsl, a, h, dh, da):
    """Through ``s = a ⊙ (1 - h²)``: ``dh = dsl ⊙ a ⊙ (-2h)`` and ``da = dsl ⊙ (1 - h²)``."""
    one = a.shape[0] == 1
    for i in range(h.shape[0]):
        r = 0 if one else i
        for j in range(h.shape[1]):
            v = dsl[i, j]
            hh = h[i, j]
            dh[i, j] = ((v * a[r, j]) * -2.0) * hh
            da[i, j] = v * (1.0 - hh * hh)


@_jit
def _mul_colsum(z, h, out):
    """``z *= 1 - h²`` then ``out = Σ_rows z``."""
    out[:] = 0.0
    for i in range(z.shape[0]):
        for j in range(z.shape[1]):
            v = z[i, j] * (1.0 - h[i, j] * h[i, j])
            z[i, j] = v
            out[j] += v


@_jit
def _add_mul(z, dh, h):
    """``z = (z + dh) ⊙ (1 - h²)``."""
    for i in range(z.shape[0]):
        for j in range(z.shape[1]):
            z[i, j] = (z[i, j] + dh[i, j]) * (1.0 - h[i, j] * h[i, j])


@_jit
def _colsum(a, out):
    out[:] = 0.0
    for i in range(a.shape[0]):
        for j in range(a.shape[1]):
            out[j] += a[i, j]


@_jit
def _mlp_residual(r, b, y, scale):
    """``r = r + b - y``; returns ``Σ r²`` and leaves ``scale · r`` in ``r``."""
    total = 0.0
    for i in range(r.shape[0]):
        for j in range(r.shape[1]):
            v = (r[i, j] + b[j]) - y[i, j]
            total += v * v
            r[i, j] = v * scale
    return total


@_jit
def _hnn_residual(g, y, dim, scale, da):
    """``r = (g_p, -g_q) - y``; returns ``Σ r²``; ``da = scale · (-r_p, r_q)`` (= ∂loss/∂g)."""
    total = 0.0
    for i in range(g.shape[0]):
        for c in range(dim):
            rq = g[i, dim + c] - y[i, c]
            rp = -g[i, c] - y[i, dim + c]
            total += rq * rq + rp * rp
            da[i, c] = -(rp * scale)
            da[i, dim + c] = rq * scale
    return total


@_jit
def _separable_residual(g_t, g_v, y, scale, da_t, da_v):
    """``r_q = ∇T̂ - y_q``, ``r_p = -∇V̂ - y_p``; returns ``Σ r²``; ``da_t = scale · r_q``,
    ``da_v = -scale · r_p``."""
    dim = g_t.shape[1]
    total = 0.0
    for i in range(g_t.shape[0]):
        for c in range(dim):
            rq = g_t[i, c] - y[i, c]
            rp = -g_v[i, c] - y[i, dim + c]
            total += rq * rq + rp * rp
            da_t[i, c] = rq * scale
            da_v[i, c] = rp * -scale
    return total


@_jit
def squared_error(f, y):
    """``Σ (f - y)²`` over all entries."""
    total = 0.0
    for i in range(f.shape[0]):
        for j in range(f.shape[1]):
            v = f[i, j] - y[i, j]
            total += v * v
    return total


@_jit
def adam(theta, grad, m, v, step, lr, beta1, beta2, eps):
    """One ``torch.optim.Adam`` update (no weight decay, no amsgrad) of the flat ``theta``, in
    torch's order of operations: ``m.lerp_(g, 1-β1)``, ``v = β2 v + (1-β2) g²``,
    ``θ += -lr/(1-β1^t) · m / (√v / √(1-β2^t) + ε)``."""
    w = 1.0 - beta1
    bc1 = 1.0 - beta1 ** step
    bc2_sqrt = (1.0 - beta2 ** step) ** 0.5
    for i in range(theta.shape[0]):
        g = grad[i]
        m[i] = m[i] + w * (g - m[i])
        v[i] = v[i] * beta2 + (1.0 - beta2) * (g * g)
        theta[i] = theta[i] + (-lr / bc1) * (m[i] / (np.sqrt(v[i]) / bc2_sqrt + eps))


def views(flat: np.ndarray, shape_list) -> list[np.ndarray]:
    """Views into ``flat`` with the given parameter shapes (NumPy twin of :func:`kernels.views`)."""
    out, i = [], 0
    for s in shape_list:
        n = int(np.prod(s))
        out.append(flat[i:i + n].reshape(s))
        i += n
    if i != flat.size:
        raise ValueError(f"flat has {flat.size} entries, the shapes need {i}")
    return out


#: How a workspace's hidden layers evaluate tanh: ``"compiled"`` (``1 - 2 / (exp(2z) + 1)`` in one
#: pass with its own ``exp``, :mod:`hnnbook.models.nptanh`: the training kernels' revision 2 and the
#: inference field's revision 3), ``"exp"`` (the same formula with NumPy's ``exp``: the training
#: kernels' revision 1 and the inference field's revision 2) or ``"numpy"`` (``np.tanh``, the
#: inference field's revision 1, :data:`hnnbook.models.inference.FIELD`).
TANH = ("compiled", "exp", "numpy")
#: The revisions of this module's training kernels (the MLP, the HNNs, the second-order and
#: Newtonian nets; :func:`hnnbook.models.kernel_revision`), each still runnable, so a retraining
#: of a committed model runs at the revision that trained it (``KERNEL.at``) and keeps its bits.
#: 2: tanh by :mod:`hnnbook.models.nptanh` (NumPy's float64 ``exp`` is a scalar libm call without
#: AVX-512, ~5 ns an element against ~1.8); 1: by NumPy's ``exp``. Round-off only.
KERNEL = Revisions("kernel_revision", {1: "exp", 2: "compiled"}, 2)


class Workspace:
    """Buffers for one network with layer sizes ``sizes = (in, hidden..., out)``, reused by every
    call; ``rows(B)`` returns views for a batch of ``B`` rows (grown on demand). ``tanh`` is one of
    :data:`TANH` (default: the way of the training kernels' :data:`KERNEL` revision in force)."""

    def __init__(self, sizes: tuple[int, ...], tanh: str | None = None):
        tanh = KERNEL.way() if tanh is None else tanh
        if tanh not in TANH:
            raise ValueError(f"tanh={tanh!r} is invalid: allowed one of {TANH}")
        self.sizes = tuple(sizes)
        self.tanh = tanh
        self._cap = 0
        self._views: dict[int, dict] = {}

    def rows(self, B: int) -> dict:
        if B > self._cap:
            self._cap, self._views = B, {}
            hid, ins = self.sizes[1:-1], self.sizes[:-2]
            e = lambda n: np.empty((B, n))  # noqa: E731
            self._buf = {
                "h": [e(n) for n in hid], "s": [e(n) for n in hid],
                "dsl": [e(n) for n in hid], "dh": [e(n) for n in hid], "da": [e(n) for n in hid],
                "a": [e(n) for n in ins], "da0": e(self.sizes[0]), "out": e(self.sizes[-1]),
                "w": [np.empty((o, i)) for i, o in zip(ins, hid, strict=False)],
            }
        if B not in self._views:
            self._views[B] = {k: (v[:B] if isinstance(v, np.ndarray) else
                                  [t if k == "w" else t[:B] for t in v]) for k, v in self._buf.items()}
            self._views[B]["tanh"] = self.tanh
        return self._views[B]


def _hidden(P, x, w) -> list[np.ndarray]:
    """``[x, h_1, ..., h_L]`` with ``h_l = tanh(h_{l-1} W_lᵀ + b_l)``, into the workspace."""
    hs = [x]
    for l, h in enumerate(w["h"]):
        np.dot(hs[-1], P[2 * l].T, out=h)
        if w["tanh"] == "compiled":
            nptanh.add_row_tanh(h, P[2 * l + 1])
        elif w["tanh"] == "exp":
            _add_row_double(h, P[2 * l + 1])
            np.exp(h, out=h)  # NumPy's exp (vectorised with AVX-512); with the division, cheaper than np.tanh
            _tanh_from_exp(h)
        else:
            _add_row(h, P[2 * l + 1])
            np.tanh(h, out=h)
        hs.append(h)
    return hs


def mlp_forward(P, x, ws: Workspace) -> np.ndarray:
    """Model A's field (a workspace buffer: copy it to keep it)."""
    w = ws.rows(x.shape[0])
    h = _hidden(P, x, w)[-1]
    out = w["out"]
    np.dot(h, P[-2].T, out=out)
    _add_row(out, P[-1])
    return out


def mlp_loss_and_grad(P, G, x, y, ws: Workspace) -> float:
    """Loss of Model A on ``(x, y)``; writes ``∂loss/∂θ`` into ``G`` (same layout as ``P``)."""
    B = x.shape[0]
    w = ws.rows(B)
    hs = _hidden(P, x, w)
    dz = w["out"]
    np.dot(hs[-1], P[-2].T, out=dz)
    loss = _mlp_residual(dz, P[-1], y, 2.0 / B) / B
    n_lin = len(P) // 2
    _colsum(dz, G[-1])
    for k in range(n_lin - 1, -1, -1):
        np.dot(dz.T, hs[k], out=G[2 * k])
        if k > 0:
            nz = w["dsl"][k - 1]
            np.dot(dz, P[2 * k], out=nz)
            _mul_colsum(nz, hs[k], G[2 * k - 1])  # through h_k = tanh(z_k), and the bias gradient of z_k
            dz = nz
    return loss


def grad_pass(P, x, w) -> np.ndarray:
    """``∇N(x)`` of a scalar tanh network (``w["a"][0]``); leaves the tape in the workspace."""
    hs = _hidden(P, x, w)
    a = w["a"] + [P[-2]]  # a_L = w_{L+1}, one row
    for l in range(len(hs) - 1, 0, -1):
        _s(hs[l], a[l], w["s"][l - 1])
        np.dot(w["s"][l - 1], P[2 * (l - 1)], out=a[l - 1])
    return a[0]


def grad_backward(P, G, x, w, da) -> None:
    """Given ``da = ∂loss/∂(∇N)`` after :func:`grad_pass` on ``x``, write ``∂loss/∂θ`` into ``G``."""
    L = len(w["h"])
    hs, s, dh = [x] + w["h"], [None] + w["s"], [None] + w["dh"]
    a = w["a"] + [P[-2]]
    for l in range(1, L + 1):
        np.dot(s[l].T, da, out=G[2 * (l - 1)])  # a_{l-1} = s_l W_l
        dsl = w["dsl"][l - 1]
        np.dot(da, P[2 * (l - 1)].T, out=dsl)
        nda = w["da"][l - 1]
        _dh_and_da(dsl, a[l], hs[l], dh[l], nda)  # through s_l = a_l ⊙ (1 - h_l²)
        da = nda
    _colsum(da, G[-2][0])  # a_L = w_{L+1}
    G[-1][:] = 0.0  # the output bias does not enter the gradient
    # forward pass: h_l = tanh(h_{l-1} W_lᵀ + b_l)
    dz = dh[L]
    _mul_colsum(dz, hs[L], G[2 * L - 1])
    for l in range(L, 0, -1):
        tw = w["w"][l - 1]
        np.dot(dz.T, hs[l - 1], out=tw)
        G[2 * (l - 1)] += tw
        if l > 1:
            nz = w["dsl"][l - 2]
            np.dot(dz, P[2 * (l - 1)], out=nz)
            _add_mul(nz, dh[l - 1], hs[l - 1])
            _colsum(nz, G[2 * l - 3])
            dz = nz


def apply_j(g: np.ndarray, dim: int) -> np.ndarray:
    """``J∇H = (∂H/∂p, -∂H/∂q)`` from ``∇H = (∂H/∂q, ∂H/∂p)`` (a new array)."""
    return np.concatenate([g[:, dim:], -g[:, :dim]], axis=1)


def hnn_forward(P, x, dim: int, ws: Workspace) -> np.ndarray:
    """Model B's field ``J∇Ĥ(x)`` (a new array)."""
    return apply_j(grad_pass(P, x, ws.rows(x.shape[0])), dim)


def hnn_loss_and_grad(P, G, x, y, dim: int, ws: Workspace) -> float:
    """Loss of Model B on ``(x, y)``; writes ``∂loss/∂θ`` into ``G``."""
    B = x.shape[0]
    w = ws.rows(B)
    g = grad_pass(P, x, w)
    da = w["da0"]
    loss = _hnn_residual(g, y, dim, 2.0 / B, da) / B
    grad_backward(P, G, x, w, da)
    return loss


def separable_forward(P_t, P_v, x, dim: int, ws_t: Workspace, ws_v: Workspace) -> np.ndarray:
    """Field of Ĥ = T̂(p) + V̂(q): ``(∇T̂(p), -∇V̂(q))`` (a new array)."""
    B = x.shape[0]
    g_t = grad_pass(P_t, np.ascontiguousarray(x[:, dim:]), ws_t.rows(B))
    g_v = grad_pass(P_v, np.ascontiguousarray(x[:, :dim]), ws_v.rows(B))
    return np.concatenate([g_t, -g_v], axis=1)


def separable_loss_and_grad(P_t, G_t, P_v, G_v, x, y, dim: int, ws_t: Workspace, ws_v: Workspace) -> float:
    """Loss of the separable HNN; the two networks' gradients are independent."""
    B = x.shape[0]
    w_t, w_v = ws_t.rows(B), ws_v.rows(B)
    p, q = np.ascontiguousarray(x[:, dim:]), np.ascontiguousarray(x[:, :dim])
    g_t, g_v = grad_pass(P_t, p, w_t), grad_pass(P_v, q, w_v)
    loss = _separable_residual(g_t, g_v, y, 2.0 / B, w_t["da0"], w_v["da0"]) / B
    grad_backward(P_t, G_t, p, w_t, w_t["da0"])
    grad_backward(P_v, G_v, q, w_v, w_v["da0"])
    return loss
