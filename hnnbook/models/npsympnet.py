"""The G-SympNet's loss gradient in closed form, in NumPy: its CPU training path (the LA-SympNet's
is :mod:`hnnbook.models.nplasympnet`).

A gradient module updates one half of the state by a function of the other half,

    u = z Kᵀ + b,   s = tanh(u),   w <- w + s (diag(a) K)    (z, w: q, p "up" or p, q "low"),

and, given ∂loss/∂w = ḡ_w (∂loss/∂z so far ḡ_z), its backward pass is

    h = ḡ_w Kᵀ,   ∂a = Σ_rows h ⊙ s,   g = h ⊙ a ⊙ (1 − s²),   ∂b = Σ_rows g,
    ∂K = gᵀ z + diag(a) sᵀ ḡ_w,   ḡ_z <- ḡ_z + g K.

The thin products with the state's d columns on the inside (``z Kᵀ``, ``ḡ_w Kᵀ``: k = d ≤ 3) and
the two that sum over the batch into ∂K are Numba loops fused with the elementwise passes around
them; the products that reduce over the width go to OpenBLAS; tanh is one compiled pass,
:func:`hnnbook.models.nptanh.tanh_` (``1 - 2 / (exp(2u) + 1)`` with its own ``exp``, the same bits
on every CPU); the batch goes through in blocks of :data:`ROW_BLOCK` rows, so a block's tapes
stay in cache. (Revision 4 of the kernel, :attr:`hnnbook.models.sympnet.GSympNet.kernel_revision`:
revision 3 built tanh from NumPy's ``exp``, a scalar libm call on a CPU without AVX-512, which was
most of the step there; revision 2 took ``np.tanh``, slower still, 20 of the pendulum step's 22 ms;
revision 1 also multiplied ``s ⊙ a`` before its product, summed ∂K by OpenBLAS and took the
batch whole. Each moves round-off only, ``benchmarks/speed/revisions.py``.) Autograd on the same map
(:func:`hnnbook.models.autodiff.numpy_kernel`) spends most of its step in ``torch.mm`` on those thin
shapes and in temporaries (``benchmarks/speed/price.py`` measures both). The map and the difference-form
loss are those of :mod:`hnnbook.models.sympnet`; tests assert the gradient equals autograd's.
"""

from __future__ import annotations

import numpy as np

from hnnbook.models import nptanh
from hnnbook.models.npkernels import jit


@jit
def _pre(z, Kt, b, u):
    """``u = z Kᵀ + b`` with ``Kt = Kᵀ`` (d, n): for each row, ``b + Σ_k z_k Kt[k]`` in k order."""
    B, d = z.shape
    n = Kt.shape[1]
    for i in range(B):
        for j in range(n):
            u[i, j] = b[j]
        for k in range(d):
            zk = z[i, k]
            for j in range(n):
                u[i, j] += zk * Kt[k, j]


@jit
def _back(gw, z, Kt, s, a, g, da, db, gKt, tkt, first):
    """One pass over the (B, n) arrays: ``h = ḡ_w Kᵀ`` row by row into ``g``, then ``da += Σ h ⊙ s``,
    ``g = h ⊙ a ⊙ (1 − s²)``, ``db += Σ g``, and, while the row is in cache, the two products that
    reduce over the batch, ``gᵀ z`` and ``sᵀ ḡ_w``, accumulated transposed (``gKt``, ``tkt``: (d, n),
    so the inner loop runs along the width). The sums start from zero at the ``first`` row block
    and continue over the next ones, row after row."""
    B, d = gw.shape
    n = Kt.shape[1]
    if first:
        da[:] = 0.0
        db[:] = 0.0
        gKt[:] = 0.0
        tkt[:] = 0.0
    for i in range(B):
        for j in range(n):
            g[i, j] = 0.0
        for k in range(d):
            gk = gw[i, k]
            for j in range(n):
                g[i, j] += gk * Kt[k, j]
        for j in range(n):
            h = g[i, j]
            sv = s[i, j]
            da[j] += h * sv
            v = (h * a[j]) * (1.0 - sv * sv)
            g[i, j] = v
            db[j] += v
        for k in range(d):
            zk = z[i, k]
            gk = gw[i, k]
            for j in range(n):
                gKt[k, j] += g[i, j] * zk
                tkt[k, j] += s[i, j] * gk


@jit
def _grad_K(gKt, tkt, a, gK):
    """``∂K = gᵀ z + diag(a) sᵀ ḡ_w`` from the batch sums of :func:`_back`."""
    for j in range(gK.shape[0]):
        for k in range(gK.shape[1]):
            gK[j, k] = gKt[k, j] + tkt[k, j] * a[j]


@jit
def _residual(q, p, x, y, dim, inv_dt, scale, gq, gp):
    """``r = ((q, p) − x) / Δt − y``; returns ``Σ r²`` and writes ``scale · r / Δt`` (∂loss/∂(q, p))."""
    total = 0.0
    for i in range(x.shape[0]):
        for c in range(dim):
            v = (q[i, c] - x[i, c]) * inv_dt - y[i, c]
            total += v * v
            gq[i, c] = v * scale * inv_dt
            v = (p[i, c] - x[i, dim + c]) * inv_dt - y[i, dim + c]
            total += v * v
            gp[i, c] = v * scale * inv_dt
    return total


class GWorkspace:
    """Buffers for one G-SympNet (module widths ``hidden``, ``dim`` degrees of freedom), reused by
    every call; ``rows(B)`` returns views for a batch of ``B`` rows, grown on demand (like
    :class:`hnnbook.models.npkernels.Workspace`), so the training batches and the validation
    blocks share one allocation."""

    def __init__(self, dim: int, hidden: tuple[int, ...]):
        self.dim, self.hidden = dim, tuple(hidden)
        self._cap = 0
        self._views: dict[int, dict] = {}

    def rows(self, B: int) -> dict:
        if B > self._cap:
            d = self.dim
            self._cap, self._views = B, {}
            self._buf = {"s": [np.empty((B, n)) for n in self.hidden], "g": [np.empty((B, n)) for n in self.hidden],
                         "z": [np.empty((B, d)) for _ in self.hidden], "q": np.empty((B, d)), "p": np.empty((B, d)),
                         "gq": np.empty((B, d)), "gp": np.empty((B, d))}
            self._fixed = {k: [np.empty((d, n)) for n in self.hidden] for k in ("kt", "gkt", "tkt")}
            self._fixed["ak"] = [np.empty((n, d)) for n in self.hidden]
        if B not in self._views:
            self._views[B] = {k: [t[:B] for t in v] if isinstance(v, list) else v[:B] for k, v in self._buf.items()}
            self._views[B] |= self._fixed
        return self._views[B]


#: Rows of a batch taken through the map and back at a time: the module tapes of a block (8 x
#: 128 x 360 float64 at the pendulum's widths) stay in the core's cache between the forward and
#: the backward pass, where a whole 512-row batch's do not (``benchmarks/speed/revisions.py``).
ROW_BLOCK = 128


def _forward(P, x, dim: int, w: dict):
    """Φ̂(x) into ``w["q"], w["p"]``, keeping each module's input half, tanh and Kᵀ for the backward pass."""
    q, p = w["q"], w["p"]
    q[:] = x[:, :dim]
    p[:] = x[:, dim:]
    for i in range(len(P) // 3):
        K, a, b = P[3 * i:3 * i + 3]
        z, upd = (q, p) if i % 2 == 0 else (p, q)
        zi, s, kt, ak = w["z"][i], w["s"][i], w["kt"][i], w["ak"][i]
        zi[:] = z
        kt[:] = K.T
        np.multiply(K, a[:, None], out=ak)
        _pre(z, kt, b, s)
        nptanh.tanh_(s)  # revision 4: tanh(u) = 1 - 2 / (exp(2u) + 1) in one pass, its exp compiled
        upd += np.dot(s, ak)
    return q, p


def g_forward(P, x, dim: int, ws: GWorkspace, block: int = ROW_BLOCK) -> np.ndarray:
    """The G-SympNet's map Φ̂(x) (a new array), in blocks of ``block`` rows (each row's arithmetic
    does not depend on the block)."""
    out = np.empty_like(x)
    for r0 in range(0, x.shape[0], block):
        q, p = _forward(P, x[r0:r0 + block], dim, ws.rows(min(block, x.shape[0] - r0)))
        out[r0:r0 + q.shape[0], :dim], out[r0:r0 + q.shape[0], dim:] = q, p
    return out


def g_loss_and_grad(P, G, x, y, dim: int, dt: float, ws: GWorkspace, block: int = ROW_BLOCK) -> float:
    """The difference-form loss ``mean ‖(Φ̂(x) − x)/Δt − y‖²`` on ``(x, y)``; writes ∂loss/∂θ into ``G``.
    The batch goes through in blocks of ``block`` rows, the parameter gradient summed over them."""
    B = x.shape[0]
    total = 0.0
    for r0 in range(0, B, block):
        xb, yb = x[r0:r0 + block], y[r0:r0 + block]
        w = ws.rows(xb.shape[0])
        q, p = _forward(P, xb, dim, w)
        gq, gp = w["gq"], w["gp"]
        total += _residual(q, p, xb, yb, dim, 1.0 / dt, 2.0 / B, gq, gp)
        for i in range(len(P) // 3 - 1, -1, -1):
            K, a = P[3 * i], P[3 * i + 1]
            ga, gb = G[3 * i + 1:3 * i + 3]
            gz, gw = (gq, gp) if i % 2 == 0 else (gp, gq)
            s, g, z = w["s"][i], w["g"][i], w["z"][i]
            _back(gw, z, w["kt"][i], s, a, g, ga, gb, w["gkt"][i], w["tkt"][i], r0 == 0)
            gz += np.dot(g, K)
    for i in range(len(P) // 3):  # the batch sums live in the workspace's fixed buffers, shared by every block
        _grad_K(w["gkt"][i], w["tkt"][i], P[3 * i + 1], G[3 * i])
    return total / B
