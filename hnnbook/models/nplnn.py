"""The LNN's input derivatives and their parameter gradient in closed form, in NumPy: its CPU
training path (:func:`hnnbook.models.lnn.tanh_lagrangian_derivatives` is the torch twin it is
tested against).

The Euler–Lagrange field needs ∂L̂/∂x ``(B, 2d)`` and ∂²L̂/∂q̇∂x ``(B, d, 2d)`` of the tanh
network. They come forward over reverse: a forward pass carries each unit's value and its d
tangents along the q̇ directions, a reverse pass the adjoint and its d tangents, so every layer's
product has 1 + d columns a row (σ₁ = 1 − s², σ₂ = −2 s σ₁, σ₃ = σ₁ (6 s² − 2)):

    forward:  z_l = W_l s_{l−1} + b_l,   ż_{l,k} = W_l ṡ_{l−1,k}   (ż_{1,k} = W_1 e_{d+k}),
              s_l = tanh(z_l),           ṡ_{l,k} = σ₁ ż_{l,k};
    reverse:  ḡ_L = w, ġ_L = 0;          a_l = σ₁ ḡ_l,   ȧ_{l,k} = σ₁ ġ_{l,k} + σ₂ ḡ_l ż_{l,k},
              [ḡ_{l−1}; ġ_{l−1}] = W_lᵀ [a_l; ȧ_l];   [∂L̂/∂x; ∂²L̂/∂q̇_k∂x] = W_1ᵀ [a_1; ȧ_{1,k}].

The parameter gradient runs that computation backwards once: up the reverse pass
(:func:`_adj_back`: ∂ḡ, ∂ġ, and the parts of ∂σ₁, ∂σ₂, ∂ż it gives), then down the forward pass
(:func:`_fwd_back`: ∂z = σ₁ ∂s + σ₂ ∂σ₁ + σ₃ ∂σ₂), with ``∂W_l`` from both passes' products.
Each pass's arrays are unit-major, ``(n, 1 + d, B)`` (block 0 the value, blocks 1..d the
tangents), so every product is one OpenBLAS call over the whole batch and every elementwise step
one Numba pass. A step costs 6 (1 + d) columns of products a hidden-to-hidden layer, where the
forward propagation of every unit's first and second derivatives that revisions 1 to 3 used
costs 3 (1 + 2d + 2d²): 24 against 75 at Kepler's d = 3, 12 against 15 at d = 1. The
Euler–Lagrange solve after it, with the loss and their gradient, is :mod:`hnnbook.models.npeuler`.

(Revision 6 of the kernel, :attr:`hnnbook.models.lnn.LNN.kernel_revision`: at d > 1 that solve
in closed form on both sides of the guard (:func:`hnnbook.models.npeuler.eln_loss`); 5: at d = 1
(:func:`hnnbook.models.npeuler.el1_loss`), d > 1 by torch's autograd; 4: forward over reverse;
revisions 1 to 3 propagated J ``(n, B, 2d)`` and T ``(n, B, d, 2d)`` forward, with
``np.tanh`` (1), ``tanh`` from NumPy's ``exp`` (2) and from :mod:`hnnbook.models.nptanh` (3). Each
moves round-off only, ``benchmarks/speed/revisions.py``.)
"""

from __future__ import annotations

import numpy as np
import torch

from hnnbook.models import nptanh
from hnnbook.models.npkernels import jit


@jit
def _fwd(Zp, b, S):
    """Layer values from the product ``Zp = W S_below`` (n, 1+d, B), block 0 before its bias:
    ``Zp[:, 0] <- s = tanh(Zp[:, 0] + b)`` kept in place, ``S = [s; σ' ż_k]``."""
    n, K, B = Zp.shape
    a1 = np.empty(B)
    for u in range(n):
        bu = b[u]
        for j in range(B):
            Zp[u, 0, j] = 2.0 * (Zp[u, 0, j] + bu)
        for j in range(B):
            s = nptanh.tanh_of_double(Zp[u, 0, j])
            Zp[u, 0, j] = s
            S[u, 0, j] = s
            a1[j] = 1.0 - s * s
        for k in range(1, K):
            for j in range(B):
                S[u, k, j] = a1[j] * Zp[u, k, j]


@jit
def _adj(G, Zp, A):
    """``A = [ḡ σ'; ġ_k σ' + ḡ σ'' ż_k]`` from ``G = [ḡ; ġ_k]`` (n, 1+d, B)."""
    n, K, B = Zp.shape
    a1, ga2 = np.empty(B), np.empty(B)
    for u in range(n):
        for j in range(B):
            s = Zp[u, 0, j]
            v = 1.0 - s * s
            a1[j] = v
            g = G[u, 0, j]
            A[u, 0, j] = g * v
            ga2[j] = g * (-2.0 * s * v)
        for k in range(1, K):
            for j in range(B):
                A[u, k, j] = G[u, k, j] * a1[j] + ga2[j] * Zp[u, k, j]


@jit
def _adj_top(w, Zp, A):
    """:func:`_adj` at the top layer, where ``ḡ = w`` and ``ġ = 0``."""
    n, K, B = Zp.shape
    ga2 = np.empty(B)
    for u in range(n):
        g = w[u]
        for j in range(B):
            s = Zp[u, 0, j]
            v = 1.0 - s * s
            A[u, 0, j] = g * v
            ga2[j] = g * (-2.0 * s * v)
        for k in range(1, K):
            for j in range(B):
                A[u, k, j] = ga2[j] * Zp[u, k, j]


@jit
def _adj_back(Ah, G, Zp, Gh, dsp, dspp, dz):
    """Through the adjoint step :func:`_adj` backwards: ``Gh = ∂[ḡ; ġ]``, and the parts of ``∂σ'``,
    ``∂σ''`` and ``∂ż`` it gives, from ``Ah = ∂A``."""
    n, K, B = Zp.shape
    a1, a2 = np.empty(B), np.empty(B)
    for u in range(n):
        for j in range(B):
            s = Zp[u, 0, j]
            v = 1.0 - s * s
            a1[j] = v
            a2[j] = -2.0 * s * v
            ah = Ah[u, 0, j]
            Gh[u, 0, j] = ah * v
            dsp[u, j] = ah * G[u, 0, j]
            dspp[u, j] = 0.0
        for k in range(1, K):
            for j in range(B):
                t = Ah[u, k, j]
                zk = Zp[u, k, j]
                g = G[u, 0, j]
                Gh[u, 0, j] += t * a2[j] * zk
                Gh[u, k, j] = t * a1[j]
                dsp[u, j] += t * G[u, k, j]
                dspp[u, j] += t * g * zk
                dz[u, k, j] = t * g * a2[j]


@jit
def _adj_back_top(Ah, w, Zp, gw, dsp, dspp, dz):
    """:func:`_adj_back` at the top layer (``ḡ = w``, ``ġ = 0``): ``gw = Σ_batch ∂ḡ``."""
    n, K, B = Zp.shape
    a2, acc = np.empty(B), np.empty(B)
    for u in range(n):
        g = w[u]
        for j in range(B):
            s = Zp[u, 0, j]
            v = 1.0 - s * s
            a2[j] = -2.0 * s * v
            ah = Ah[u, 0, j]
            acc[j] = ah * v
            dsp[u, j] = ah * g
            dspp[u, j] = 0.0
        for k in range(1, K):
            for j in range(B):
                t = Ah[u, k, j]
                zk = Zp[u, k, j]
                acc[j] += t * a2[j] * zk
                dspp[u, j] += t * g * zk
                dz[u, k, j] = t * g * a2[j]
        tot = 0.0
        for j in range(B):
            tot += acc[j]
        gw[u] = tot


@jit
def _fwd_back(Sh, Zp, dsp, dspp, dz, Zh, gb):
    """Through :func:`_fwd` backwards: ``Zh = ∂[z; ż]`` and ``gb = Σ_batch ∂z`` from ``Sh = ∂S``
    (None at the top layer, whose ``S`` no product reads) and the adjoint step's parts."""
    n, K, B = Zp.shape
    a1, sp = np.empty(B), np.empty(B)
    top = Sh is None
    for u in range(n):
        for j in range(B):
            s = Zp[u, 0, j]
            a1[j] = 1.0 - s * s
            sp[j] = dsp[u, j]
        for k in range(1, K):
            if top:
                for j in range(B):
                    Zh[u, k, j] = dz[u, k, j]
            else:
                for j in range(B):
                    t = Sh[u, k, j]
                    Zh[u, k, j] = dz[u, k, j] + t * a1[j]
                    sp[j] += t * Zp[u, k, j]
        tot = 0.0
        for j in range(B):
            s = Zp[u, 0, j]
            v = a1[j]
            r = sp[j] * (-2.0 * s * v) + dspp[u, j] * v * (6.0 * s * s - 2.0)
            if not top:
                r += Sh[u, 0, j] * v
            Zh[u, 0, j] = r
            tot += r
        gb[u] = tot


class Workspace:
    """The arrays of :func:`derivatives` and :func:`backward`, made once per shape and reused by
    every step (as :class:`hnnbook.models.npkernels.Workspace` holds the MLP kernels'): a Kepler
    LNN's dozens of 2 MB arrays a step, allocated afresh, are each mapped and faulted in page by
    page, which cost a third of its step (``benchmarks/speed/README.md``).

    A forward's tape lives until the next forward: :func:`backward` refuses a tape that a later
    forward has overwritten (the training step runs forward, then backward, then the next
    forward; a validation pass runs forwards only)."""

    def __init__(self):
        self._arrays: dict = {}
        self.generation = 0

    def get(self, name, shape) -> np.ndarray:
        """The array kept under ``(name, shape)`` (uninitialised the first time)."""
        key = (name, tuple(shape))
        a = self._arrays.get(key)
        if a is None:
            a = self._arrays[key] = np.empty(shape)
        return a


class _Fresh:
    """:class:`Workspace`'s interface, a new array every time (a call without a workspace)."""

    generation = 0

    @staticmethod
    def get(name, shape) -> np.ndarray:
        return np.empty(shape)


def derivatives(P, x: np.ndarray, dim: int, ws: Workspace | None = None):
    """∂L̂/∂x ``(B, 2d)``, ∂²L̂/∂q̇∂x ``(B, d, 2d)`` (new arrays) and the tape for :func:`backward`;
    ``P = [W1, b1, ..., w, b_out]`` as NumPy arrays; the tape's arrays are ``ws``'s (new ones
    without it)."""
    ws = _Fresh() if ws is None else ws
    ws.generation += 1
    Ws, bs = P[0::2], P[1::2]
    B, K = x.shape[0], 1 + dim
    L = len(Ws) - 1
    Zs, Ss = [], []
    for l in range(L):
        W, n = Ws[l], Ws[l].shape[0]
        Zp = ws.get(("Z", l), (n, K, B))
        if l == 0:  # the state's tangents along q̇_k are the unit vectors: ż_{1,k} = W_1's column d + k
            first = ws.get("first", (n, B))
            np.dot(W, x.T, out=first)
            Zp[:, 0, :] = first
            Zp[:, 1:, :] = W[:, dim:, None]
        else:
            np.dot(W, Ss[-1].reshape(W.shape[1], -1), out=Zp.reshape(n, -1))
        S = ws.get(("S", l), (n, K, B))
        _fwd(Zp, bs[l], S)
        Zs.append(Zp)
        Ss.append(S)
    As, Gs = [None] * L, [None] * L
    A = ws.get(("A", L - 1), Zs[-1].shape)
    _adj_top(Ws[-1][0], Zs[-1], A)
    As[-1] = A
    for l in range(L - 1, 0, -1):
        n, m = Ws[l].shape
        G = ws.get(("G", l - 1), (m, K, B))
        np.dot(Ws[l].T, A.reshape(n, -1), out=G.reshape(m, -1))
        A = ws.get(("A", l - 1), (m, K, B))
        _adj(G, Zs[l - 1], A)
        Gs[l - 1], As[l - 1] = G, A
    O = ws.get("O", (2 * dim, K, B))
    np.dot(Ws[0].T, A.reshape(Ws[0].shape[0], -1), out=O.reshape(2 * dim, -1))
    grad = np.ascontiguousarray(O[:, 0, :].T)
    hess = np.ascontiguousarray(O[:, 1:, :].transpose(2, 1, 0))
    return grad, hess, (x, Zs, Ss, As, Gs, ws, ws.generation)


def backward(P, tape, g_grad: np.ndarray, g_hess: np.ndarray, dim: int) -> list[np.ndarray]:
    """∂loss/∂θ (a list of new arrays in ``P``'s order) from ∂loss/∂(∂L̂/∂x) ``(B, 2d)`` and
    ∂loss/∂(∂²L̂/∂q̇∂x) ``(B, d, 2d)``; the output bias's is zero (no derivative of L̂ sees it).

    Raises:
        RuntimeError: a later :func:`derivatives` on the same workspace overwrote the tape.
    """
    x, Zs, Ss, As, Gs, ws, generation = tape
    if ws.generation != generation:
        raise RuntimeError("the LNN kernel's tape was overwritten by a later forward on its workspace "
                           "before its backward ran")
    Ws = P[0::2]
    L = len(Ws) - 1
    B, K = x.shape[0], 1 + dim
    grads = [None] * len(P)
    top = ws.get("top", (2 * dim, K, B))  # ∂ of W_1ᵀ [a_1; ȧ_1], the outputs
    top[:, 0, :] = g_grad.T
    top[:, 1:, :] = g_hess.transpose(2, 1, 0)
    n1 = Ws[0].shape[0]
    gW = [None] * L
    gW[0] = np.dot(As[0].reshape(n1, -1), top.reshape(2 * dim, -1).T)
    Ah = ws.get(("Ah", 0), (n1, K, B))
    np.dot(Ws[0], top.reshape(2 * dim, -1), out=Ah.reshape(n1, -1))
    parts = []
    for l in range(L):  # up the reverse pass
        n = Ws[l].shape[0]
        dsp, dspp, dz = ws.get(("dsp", l), (n, B)), ws.get(("dspp", l), (n, B)), ws.get(("dz", l), (n, K, B))
        if l < L - 1:
            Gh = ws.get(("Gh", l), (n, K, B))
            _adj_back(Ah, Gs[l], Zs[l], Gh, dsp, dspp, dz)
            up = Ws[l + 1].shape[0]
            gW[l + 1] = np.dot(As[l + 1].reshape(up, -1), Gh.reshape(n, -1).T)
            Ah = ws.get(("Ah", l + 1), (up, K, B))
            np.dot(Ws[l + 1], Gh.reshape(n, -1), out=Ah.reshape(up, -1))
        else:
            gw = np.empty(n)
            _adj_back_top(Ah, Ws[-1][0], Zs[l], gw, dsp, dspp, dz)
            grads[-2], grads[-1] = gw[None, :], np.zeros_like(P[-1])
        parts.append((dsp, dspp, dz))
    Sh = None
    for l in range(L - 1, -1, -1):  # down the forward pass
        n = Ws[l].shape[0]
        Zh, gb = ws.get(("Zh", l), (n, K, B)), np.empty(n)
        _fwd_back(Sh, Zs[l], *parts[l], Zh, gb)
        if l > 0:
            m = Ws[l].shape[1]
            gW[l] += np.dot(Zh.reshape(n, -1), Ss[l - 1].reshape(m, -1).T)
            Sh = ws.get(("Sh", l - 1), (m, K, B))
            np.dot(Ws[l].T, Zh.reshape(n, -1), out=Sh.reshape(m, -1))
        else:
            gW[0] += np.dot(Zh[:, 0, :], x)
            gW[0][:, dim:] += Zh[:, 1:, :].sum(2)
        grads[2 * l], grads[2 * l + 1] = gW[l], gb
    return grads


class LagrangianDerivatives(torch.autograd.Function):
    """``(∂L̂/∂x, ∂²L̂/∂q̇∂x)`` of the tanh network with CPU parameters ``params``, differentiable
    once in the parameters (the state gets no gradient); its tape in the :class:`Workspace` ``ws``
    (None: new arrays)."""

    @staticmethod
    def forward(ctx, x, dim, ws, *params):
        P = [p.detach().numpy() for p in params]
        grad, hess, tape = derivatives(P, x.detach().numpy(), dim, ws)
        ctx.tape, ctx.P, ctx.dim = tape, P, dim
        return torch.from_numpy(grad), torch.from_numpy(hess)

    @staticmethod
    def backward(ctx, g_grad, g_hess):
        grads = backward(ctx.P, ctx.tape, np.ascontiguousarray(g_grad.numpy()), np.ascontiguousarray(g_hess.numpy()),
                         ctx.dim)
        return (None, None, None, *(torch.from_numpy(g) for g in grads))
