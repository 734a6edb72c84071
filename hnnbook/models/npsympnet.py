"""The SympNets' loss gradients in closed form, in NumPy: their CPU training path (the LA-SympNet's
is at the end of the module).

A gradient module updates one half of the state by a function of the other half,

    u = z Kᵀ + b,   s = tanh(u),   w <- w + s (diag(a) K)    (z, w: q, p "up" or p, q "low"),

and, given ∂loss/∂w = ḡ_w (∂loss/∂z so far ḡ_z), its backward pass is

    h = ḡ_w Kᵀ,   ∂a = Σ_rows h ⊙ s,   g = h ⊙ a ⊙ (1 − s²),   ∂b = Σ_rows g,
    ∂K = gᵀ z + diag(a) sᵀ ḡ_w,   ḡ_z <- ḡ_z + g K.

The thin products with the state's d columns on the inside (``z Kᵀ``, ``ḡ_w Kᵀ``: k = d ≤ 3) and
the two that sum over the batch into ∂K are Numba loops fused with the elementwise passes around
them; the products that reduce over the width go to OpenBLAS; tanh is NumPy's; the batch goes
through in blocks of :data:`ROW_BLOCK` rows, so a block's tapes stay in cache. (Revision 2 of the
kernel, :attr:`hnnbook.models.sympnet.GSympNet.kernel_revision`: revision 1 multiplied ``s ⊙ a``
before its product, summed ∂K by OpenBLAS and took the batch whole; the same arithmetic in
another order, 1.3–2× slower, ``benchmarks/speed/revisions.py``.) Autograd on the same map
(:func:`hnnbook.models.autodiff.numpy_kernel`) spends most of its step in ``torch.mm`` on those thin
shapes and in temporaries (``benchmarks/speed/price.py`` measures both). The map and the difference-form
loss are those of :mod:`hnnbook.models.sympnet`; tests assert the gradient equals autograd's.
"""

from __future__ import annotations

import numpy as np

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
        np.tanh(s, out=s)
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


# --- The LA-SympNet ------------------------------------------------------------------------------
#
# An LA-SympNet's arrays are (B, d) with d ≤ 3 and its matrices d x d: autograd spends its step on
# the ~2,000 operations' dispatch, not on arithmetic. Here the state is held transposed, (2, d, B),
# and each operation runs on every row at once in compiled loops over the rows (which LLVM
# vectorises): the map in segments between the activations, whose tanh is NumPy's on the whole
# half, and the reverse pass in one call, each parameter's sum over the rows taken in eight
# interleaved partial sums. (Revision 3 of the kernel, :attr:`hnnbook.models.sympnet.LASympNet.kernel_revision`:
# revision 2 ran the map and its reverse pass row by row with the C library's scalar tanh and
# summed over the rows one by one; the same arithmetic per row otherwise, 4-7x slower,
# ``benchmarks/speed/revisions.py``.) Each operation is one of
#
#     LIN_UP   p <- p + q S,  S = A + Aᵀ       LIN_LOW  q <- q + p S
#     BIAS     q <- q + b_q,  p <- p + b_p
#     ACT_UP   p <- p + a ⊙ tanh(q)             ACT_LOW  q <- q + a ⊙ tanh(p)
#
# with its parameters at an offset of the flat parameter vector; the reverse pass reads the
# input half each shear saw (kept in ``zs``) and, for the activations, its tanh (``ts``):
#
#     shear by z S:    ∂A += z ḡ_wᵀ + ḡ_w zᵀ,   ḡ_z += S ḡ_w
#     shear by a⊙t:    ∂a += ḡ_w ⊙ t,          ḡ_z += ḡ_w ⊙ a ⊙ (1 − t²)
#     bias:            ∂b += ḡ.

LIN_UP, LIN_LOW, BIAS, ACT_UP, ACT_LOW = range(5)


def la_layout(dim: int, hidden: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """``(ops, offsets)``: the LA-SympNet's operations in map order and where each one's
    parameters start in the flat vector (the order of :class:`hnnbook.models.sympnet.LASympNet`'s
    parameters: per layer ``A_1..A_m, b_q, b_p, a``, then the final module's ``A_1..A_m, b_q, b_p``)."""
    ops, offs, at = [], [], 0
    for layer, m in enumerate((*hidden, hidden[-1])):
        for j in range(m):
            ops.append(LIN_UP if j % 2 == 0 else LIN_LOW)
            offs.append(at)
            at += dim * dim
        ops.append(BIAS)
        offs.append(at)
        at += 2 * dim
        if layer < len(hidden):
            ops.append(ACT_UP if layer % 2 == 0 else ACT_LOW)
            offs.append(at)
            at += dim
    return np.array(ops, dtype=np.int64), np.array(offs, dtype=np.int64)


@jit
def _rows_dot(a, b):
    """``Σ_r a[r] b[r]`` in eight interleaved partial sums (their fixed order: IEEE arithmetic,
    the same on every machine), then the tail."""
    B = a.shape[0]
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    n8 = B - B % 8
    for r in range(0, n8, 8):
        s0 += a[r] * b[r]
        s1 += a[r + 1] * b[r + 1]
        s2 += a[r + 2] * b[r + 2]
        s3 += a[r + 3] * b[r + 3]
        s4 += a[r + 4] * b[r + 4]
        s5 += a[r + 5] * b[r + 5]
        s6 += a[r + 6] * b[r + 6]
        s7 += a[r + 7] * b[r + 7]
    t = ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))
    for r in range(n8, B):
        t += a[r] * b[r]
    return t


@jit
def _rows_sum(a):
    B = a.shape[0]
    s0 = s1 = s2 = s3 = s4 = s5 = s6 = s7 = 0.0
    n8 = B - B % 8
    for r in range(0, n8, 8):
        s0 += a[r]
        s1 += a[r + 1]
        s2 += a[r + 2]
        s3 += a[r + 3]
        s4 += a[r + 4]
        s5 += a[r + 5]
        s6 += a[r + 6]
        s7 += a[r + 7]
    t = ((s0 + s1) + (s2 + s3)) + ((s4 + s5) + (s6 + s7))
    for r in range(n8, B):
        t += a[r]
    return t


@jit
def _la_run(theta, ops, offs, o0, o1, S, zs, ts, acc):
    """Operations ``o0 .. o1 - 1`` of the map on the state ``S`` (2, d, B) (``S[0]`` q, ``S[1]`` p),
    every row at once; an activation at ``o0`` reads its tanh from ``ts[o0]``."""
    d, B = S.shape[1], S.shape[2]
    for o in range(o0, o1):
        k, off = ops[o], offs[o]
        if k == BIAS:
            for h in range(2):
                for c in range(d):
                    b = theta[off + h * d + c]
                    row = S[h, c]
                    for r in range(B):
                        row[r] += b
            continue
        h = 0 if (k == LIN_UP or k == ACT_UP) else 1
        Z, W = S[h], S[1 - h]
        if (k == LIN_UP or k == LIN_LOW) and d == 1:  # the same arithmetic in one pass
            s, z, w, zc = theta[off] + theta[off], Z[0], W[0], zs[o, 0]
            for r in range(B):
                v = z[r]
                zc[r] = v
                w[r] += v * s
        elif k == LIN_UP or k == LIN_LOW:
            for c in range(d):
                zc, zr = zs[o, c], Z[c]
                for r in range(B):
                    zc[r] = zr[r]
            for c2 in range(d):
                s = theta[off + c2] + theta[off + c2 * d]
                z0 = Z[0]
                for r in range(B):
                    acc[r] = z0[r] * s
                for c1 in range(1, d):
                    s = theta[off + c1 * d + c2] + theta[off + c2 * d + c1]
                    zr = Z[c1]
                    for r in range(B):
                        acc[r] += zr[r] * s
                wr = W[c2]
                for r in range(B):
                    wr[r] += acc[r]
        else:
            for c in range(d):
                a, t, wr = theta[off + c], ts[o, c], W[c]
                for r in range(B):
                    wr[r] += t[r] * a


@jit
def _la_load(x, S):
    d, B = S.shape[1], S.shape[2]
    for r in range(B):
        for c in range(d):
            S[0, c, r] = x[r, c]
            S[1, c, r] = x[r, d + c]


@jit
def _la_out(x, dt, S, out):
    d, B = S.shape[1], S.shape[2]
    for r in range(B):
        for c in range(d):
            out[r, c] = (S[0, c, r] - x[r, c]) / dt
            out[r, d + c] = (S[1, c, r] - x[r, d + c]) / dt


@jit
def _la_back(theta, ops, offs, x, y, dt, S, zs, ts, GS, grad):
    d, B = S.shape[1], S.shape[2]
    total = 0.0
    for r in range(B):
        for c in range(d):
            vq = (S[0, c, r] - x[r, c]) / dt - y[r, c]
            vp = (S[1, c, r] - x[r, d + c]) / dt - y[r, d + c]
            total += vq * vq + vp * vp
            GS[0, c, r] = 2.0 * vq / (B * dt)
            GS[1, c, r] = 2.0 * vp / (B * dt)
    grad[:] = 0.0
    for o in range(ops.size - 1, -1, -1):
        k, off = ops[o], offs[o]
        if k == BIAS:
            for h in range(2):
                for c in range(d):
                    grad[off + h * d + c] += _rows_sum(GS[h, c])
            continue
        h = 0 if (k == LIN_UP or k == ACT_UP) else 1
        gz, gw = GS[h], GS[1 - h]
        if k == LIN_UP or k == LIN_LOW:
            Z = zs[o]
            for c1 in range(d):
                for c2 in range(d):  # on the diagonal the two sums are one, doubled (exactly)
                    grad[off + c1 * d + c2] += (2.0 * _rows_dot(Z[c1], gw[c1]) if c1 == c2 else
                                                _rows_dot(Z[c1], gw[c2]) + _rows_dot(Z[c2], gw[c1]))
            for c1 in range(d):
                gr = gz[c1]
                for c2 in range(d):
                    s = theta[off + c1 * d + c2] + theta[off + c2 * d + c1]
                    gwr = gw[c2]
                    for r in range(B):
                        gr[r] += s * gwr[r]
        else:
            for c in range(d):
                a, t, gwr, gr = theta[off + c], ts[o, c], gw[c], gz[c]
                grad[off + c] += _rows_dot(gwr, t)
                for r in range(B):
                    tt = t[r]
                    gr[r] += gwr[r] * a * (1.0 - tt * tt)
    return total


class LAKernel:
    """The LA-SympNet's ``(loss_and_grad, forward)`` on the NumPy engine's parameter views.

    The views are those of one flat vector (:func:`hnnbook.models.npkernels.views`); the kernel
    reads that vector itself (``P[0].base``), and concatenates the views only where they are not
    one (tests' hand-built lists). The map runs as compiled segments between the activations, each
    activation's tanh by NumPy on the whole half in between; buffers are kept per batch size."""

    def __init__(self, dim: int, hidden: tuple[int, ...], dt: float):
        self.dim, self.dt = dim, float(dt)
        self.ops, self.offs = la_layout(dim, tuple(hidden))
        #: (operation index, the half it reads: 0 for q, 1 for p) of every activation
        self.acts = [(o, 0 if k == ACT_UP else 1) for o, k in enumerate(self.ops) if k in (ACT_UP, ACT_LOW)]
        self._buf: dict[int, tuple] = {}
        self._seen: dict[int, tuple] = {}

    def _buffers(self, B):
        if B not in self._buf:
            n, d = self.ops.size, self.dim
            self._buf[B] = (np.empty((2, d, B)), np.empty((2, d, B)), np.empty((n, d, B)), np.empty((n, d, B)),
                            np.empty(B))
        return self._buf[B]

    def _map(self, theta, x):
        """Φ̂(x) into the state buffer ``S`` (2, d, B), the tapes filled for the reverse pass."""
        S, GS, zs, ts, acc = self._buffers(x.shape[0])
        _la_load(x, S)
        o = 0
        for a, h in self.acts:
            _la_run(theta, self.ops, self.offs, o, a, S, zs, ts, acc)
            np.tanh(S[h], out=ts[a])
            o = a
        _la_run(theta, self.ops, self.offs, o, self.ops.size, S, zs, ts, acc)
        return S, GS, zs, ts

    def _flat(self, views):
        """``(vector, shared)``: the flat vector behind ``views`` (shared) or a copy of them. A
        list found to be views of one vector is remembered (a reference to it is kept, so its
        identity cannot pass to another list) and not checked again: the engine hands the kernel
        the same two lists every step, and checking 118 views costs ~10 µs, a tenth of a step."""
        hit = self._seen.get(id(views))
        if hit is not None and hit[0] is views and views[0].base is hit[1]:
            return hit[1], True
        base = views[0].base
        size = sum(v.size for v in views)
        if (base is not None and base.ndim == 1 and base.size == size and base.flags.c_contiguous
                and all(v.base is base for v in views)
                and views[0].__array_interface__["data"][0] == base.__array_interface__["data"][0]):
            if len(self._seen) >= 8:
                self._seen.clear()
            self._seen[id(views)] = (views, base)
            return base, True
        return np.concatenate([v.ravel() for v in views]), False

    def loss_and_grad(self, P, G, x, y) -> float:
        theta, _ = self._flat(P)
        grad, shared = self._flat(G)
        if not shared:
            grad = np.empty_like(grad)
        S, GS, zs, ts = self._map(theta, x)
        total = _la_back(theta, self.ops, self.offs, x, y, self.dt, S, zs, ts, GS, grad)
        if not shared:
            at = 0
            for g in G:
                g.reshape(-1)[:] = grad[at:at + g.size]
                at += g.size
        return total / x.shape[0]

    def forward(self, P, x) -> np.ndarray:
        theta, _ = self._flat(P)
        out = np.empty_like(x)
        _la_out(x, self.dt, self._map(theta, x)[0], out)
        return out
