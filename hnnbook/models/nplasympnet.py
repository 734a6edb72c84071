"""The LA-SympNet's loss gradient in NumPy: its CPU training path.

An LA-SympNet's arrays are (B, d) with d ≤ 3 and its matrices d x d: autograd spends its step on
the ~2,000 operations' dispatch, not on arithmetic. Here the state is held transposed, (2, d, B),
and each operation runs on every row at once in compiled loops over the rows (which LLVM
vectorises): the map in segments between the activations, whose tanh is one compiled pass on
the whole half (:func:`hnnbook.models.nptanh.tanh_into`), and the reverse pass in one call, each
parameter's sum over the rows taken in eight interleaved partial sums. (Revision 4 of the kernel,
:attr:`hnnbook.models.sympnet.LASympNet.kernel_revision`: revision 3 took NumPy's ``tanh``,
scalar without AVX-512; revision 2 ran the map and its reverse pass row by row with the C
library's scalar tanh and summed over the rows one by one; the same arithmetic per row
otherwise, 4-7x slower, ``benchmarks/speed/revisions.py``.) Each operation is one of

    LIN_UP   p <- p + q S,  S = A + Aᵀ       LIN_LOW  q <- q + p S
    BIAS     q <- q + b_q,  p <- p + b_p
    ACT_UP   p <- p + a ⊙ tanh(q)             ACT_LOW  q <- q + a ⊙ tanh(p)

with its parameters at an offset of the flat parameter vector; the reverse pass reads the
input half each shear saw (kept in ``zs``) and, for the activations, its tanh (``ts``):

    shear by z S:    ∂A += z ḡ_wᵀ + ḡ_w zᵀ,   ḡ_z += S ḡ_w
    shear by a⊙t:    ∂a += ḡ_w ⊙ t,          ḡ_z += ḡ_w ⊙ a ⊙ (1 − t²)
    bias:            ∂b += ḡ.
"""

from __future__ import annotations

import numpy as np

from hnnbook.models import nptanh
from hnnbook.models.npkernels import jit

#: The operations of the map (:func:`la_layout`).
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
            nptanh.tanh_into(S[h], ts[a])  # revision 4: the compiled tanh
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

    def flow_map(self, theta, x) -> np.ndarray:
        """Φ̂(x) itself (a new array ``(B, 2d)``), the state one step later, for the flat parameter
        vector ``theta``: what a rollout iterates."""
        S = self._map(theta, x)[0]
        return np.concatenate([S[0].T, S[1].T], axis=1)
