"""The LNN's input derivatives and their parameter gradient in closed form, in NumPy: its CPU
training path (:func:`hnnbook.models.lnn.tanh_lagrangian_derivatives` is the torch twin it is
tested against).

The tanh network's unit values ``s``, first derivatives ``J`` (n, B, 2d) with respect to the
state and second derivatives ``T`` (n, B, d, 2d) with respect to (q̇, state) are propagated
forward, layer by layer (σ₁ = 1 − s², σ₂ = −2 s σ₁, ``Ĵ = W J``, ``T̂ = W T``):

    J = σ₁ ⊙ Ĵ,     T_vc = σ₂ ⊙ Ĵ_{d+v} Ĵ_c + σ₁ ⊙ T̂_vc,

and the network's ∂L̂/∂x and ∂²L̂/∂q̇∂x are ``w J`` and ``w T`` for the output weights ``w``.
The backward pass runs the same recursion in reverse: given ∂/∂J and ∂/∂T of a layer,

    ∂Ĵ_c = σ₁ ∂J_c + σ₂ Σ_v ∂T_vc Ĵ_{d+v}  (+ σ₂ Σ_c' ∂T_vc' Ĵ_c' at c = d + v),   ∂T̂ = σ₁ ∂T,
    ∂σ₁ = Σ ∂J Ĵ + Σ ∂T T̂,   ∂σ₂ = Σ_vc ∂T_vc Ĵ_{d+v} Ĵ_c,
    ∂a = σ₁ (∂s − 2 s ∂σ₁ + (6 s² − 2) ∂σ₂),

then ``∂W = ∂a sᵀ + ∂Ĵ Jᵀ + ∂T̂ Tᵀ`` of the layer below and ``∂(s, J, T)`` below ``= Wᵀ ∂(a, Ĵ, T̂)``.
Every product is one OpenBLAS call over the whole batch (unit-major layout); every elementwise
step between them is one Numba pass, so a step allocates no (n, B, d, 2d) temporaries beyond
the tape. The Euler–Lagrange solve after it stays in torch (its arrays are (B, d, 2d)).

(Revision 3 of the kernel, :attr:`hnnbook.models.lnn.LNN.kernel_revision`: the units' ``tanh``,
``1 - 2 / (exp(2z) + 1)``, is one compiled pass with its own ``exp``
(:func:`hnnbook.models.nptanh.add_col_tanh`, the same bits on every CPU); revision 2 took NumPy's
``exp`` for it, revision 1 ``np.tanh``, both scalar without AVX-512. Round-off only.)
"""

from __future__ import annotations

import numpy as np
import torch

from hnnbook.models import nptanh
from hnnbook.models.npkernels import jit


@jit
def _layer(s, Ja, Ta, dim, J, T, s1, s2):
    """``J = σ₁ Ĵ``, ``T_vc = σ₂ Ĵ_{d+v} Ĵ_c + σ₁ T̂_vc`` (layer 1: Ĵ = W and T̂ = 0, passed as
    broadcast views)."""
    n, B = s.shape
    K = 2 * dim
    for u in range(n):
        for b in range(B):
            sv = s[u, b]
            a1 = 1.0 - sv * sv
            a2 = -2.0 * sv * a1
            s1[u, b] = a1
            s2[u, b] = a2
            for c in range(K):
                J[u, b, c] = a1 * Ja[u, b, c]
            for v in range(dim):
                jv = a2 * Ja[u, b, dim + v]
                for c in range(K):
                    T[u, b, v * K + c] = jv * Ja[u, b, c] + a1 * Ta[u, b, v * K + c]


@jit
def _back_layer(gJ, gT, gs, s, s1, s2, Ja, Ta, dim, gJa, gTa, ga):
    """Through layer l > 1: ``∂Ĵ``, ``∂T̂`` and ``∂a`` from ``∂J``, ``∂T`` and ``∂s`` (module docstring)."""
    n, B = s.shape
    K = 2 * dim
    for u in range(n):
        for b in range(B):
            a1 = s1[u, b]
            a2 = s2[u, b]
            g1 = 0.0
            g2 = 0.0
            for c in range(K):
                g1 += gJ[u, b, c] * Ja[u, b, c]
                gJa[u, b, c] = a1 * gJ[u, b, c]
            for v in range(dim):
                jv = Ja[u, b, dim + v]
                acc = 0.0
                for c in range(K):
                    t = gT[u, b, v * K + c]
                    g1 += t * Ta[u, b, v * K + c]
                    gTa[u, b, v * K + c] = a1 * t
                    g2 += t * jv * Ja[u, b, c]
                    gJa[u, b, c] += a2 * t * jv
                    acc += t * Ja[u, b, c]
                gJa[u, b, dim + v] += a2 * acc
            sv = s[u, b]
            ga[u, b] = a1 * (gs[u, b] - 2.0 * sv * g1 + (6.0 * sv * sv - 2.0) * g2)


@jit
def _back_first(gJ, gT, gs, s, s1, s2, W, dim, ga, gW):
    """Through layer 1: ``∂a`` into ``ga`` and the direct part of ``∂W`` (through Ĵ = W) into ``gW``."""
    n, B = s.shape
    K = 2 * dim
    for u in range(n):
        for c in range(K):
            gW[u, c] = 0.0
        for b in range(B):
            a1 = s1[u, b]
            a2 = s2[u, b]
            g1 = 0.0
            g2 = 0.0
            for c in range(K):
                g1 += gJ[u, b, c] * W[u, c]
                gW[u, c] += a1 * gJ[u, b, c]
            for v in range(dim):
                wv = W[u, dim + v]
                acc = 0.0
                for c in range(K):
                    t = gT[u, b, v * K + c]
                    g2 += t * wv * W[u, c]
                    gW[u, c] += a2 * t * wv
                    acc += t * W[u, c]
                gW[u, dim + v] += a2 * acc
            sv = s[u, b]
            ga[u, b] = a1 * (gs[u, b] - 2.0 * sv * g1 + (6.0 * sv * sv - 2.0) * g2)


def derivatives(P, x: np.ndarray, dim: int):
    """∂L̂/∂x ``(B, 2d)``, ∂²L̂/∂q̇∂x ``(B, d, 2d)`` and the tape for :func:`backward`;
    ``P = [W1, b1, ..., w, b_out]`` as NumPy arrays."""
    Ws, bs = P[0::2], P[1::2]
    B, K = x.shape[0], 2 * dim
    tape = []
    s_prev, J_prev, T_prev = x.T, None, None
    for l, (W, b) in enumerate(zip(Ws[:-1], bs[:-1], strict=True)):
        n = W.shape[0]
        s = np.dot(W, s_prev)
        nptanh.add_col_tanh(s, b)  # revision 3: tanh in one compiled pass (its own exp)
        J, T = np.empty((n, B, K)), np.empty((n, B, dim * K))
        s1, s2 = np.empty((n, B)), np.empty((n, B))
        if l == 0:  # the state's derivatives are the identity: Ĵ = W for every sample, T̂ = 0
            _layer(s, np.broadcast_to(W[:, None, :], (n, B, K)), np.broadcast_to(0.0, (n, B, dim * K)),
                   dim, J, T, s1, s2)
            tape.append((s_prev, None, None, s, s1, s2, None, None))
        else:
            m = W.shape[1]
            Ja = np.dot(W, J_prev.reshape(m, -1)).reshape(n, B, K)
            Ta = np.dot(W, T_prev.reshape(m, -1)).reshape(n, B, dim * K)
            _layer(s, Ja, Ta, dim, J, T, s1, s2)
            tape.append((s_prev, J_prev, T_prev, s, s1, s2, Ja, Ta))
        s_prev, J_prev, T_prev = s, J, T
    w = Ws[-1]
    m = w.shape[1]
    grad = np.dot(w, J_prev.reshape(m, -1)).reshape(B, K)
    hess = np.dot(w, T_prev.reshape(m, -1)).reshape(B, dim, K)
    return grad, hess, (tape, J_prev, T_prev)


def backward(P, tape, g_grad: np.ndarray, g_hess: np.ndarray, dim: int) -> list[np.ndarray]:
    """∂loss/∂θ (a list in ``P``'s order) from ∂loss/∂(∂L̂/∂x) ``(B, 2d)`` and ∂loss/∂(∂²L̂/∂q̇∂x)
    ``(B, d, 2d)``; the output bias's is zero (no derivative of L̂ sees it)."""
    layers, J_top, T_top = tape
    Ws = P[0::2]
    w = Ws[-1]
    B, K = g_grad.shape
    m = w.shape[1]
    grads = [None] * len(P)
    grads[-2] = (np.dot(J_top.reshape(m, -1), g_grad.reshape(-1)) + np.dot(T_top.reshape(m, -1), g_hess.reshape(-1)))[None, :]
    grads[-1] = np.zeros_like(P[-1])
    gJ = np.multiply.outer(w[0], g_grad)                    # (n, B, K)
    gT = np.multiply.outer(w[0], g_hess.reshape(B, -1))     # (n, B, d K)
    gs = np.zeros((m, B))
    for l in range(len(layers) - 1, -1, -1):
        s_in, J_in, T_in, s, s1, s2, Ja, Ta = layers[l]
        W = Ws[l]
        n = W.shape[0]
        ga = np.empty((n, B))
        if l == 0:
            gW = np.empty_like(W)
            _back_first(gJ, gT, gs, s, s1, s2, W, dim, ga, gW)
            gW += np.dot(ga, s_in.T)
        else:
            gJa, gTa = np.empty_like(Ja), np.empty_like(Ta)
            _back_layer(gJ, gT, gs, s, s1, s2, Ja, Ta, dim, gJa, gTa, ga)
            mi = W.shape[1]
            gW = np.dot(ga, s_in.T)
            gW += np.dot(gJa.reshape(n, -1), J_in.reshape(mi, -1).T)
            gW += np.dot(gTa.reshape(n, -1), T_in.reshape(mi, -1).T)
            gs = np.dot(W.T, ga)
            gJ = np.dot(W.T, gJa.reshape(n, -1)).reshape(mi, B, K)
            gT = np.dot(W.T, gTa.reshape(n, -1)).reshape(mi, B, -1)
        grads[2 * l], grads[2 * l + 1] = gW, ga.sum(1)
    return grads


class LagrangianDerivatives(torch.autograd.Function):
    """``(∂L̂/∂x, ∂²L̂/∂q̇∂x)`` of the tanh network with CPU parameters ``params``, differentiable
    once in the parameters (the state gets no gradient)."""

    @staticmethod
    def forward(ctx, x, dim, *params):
        P = [p.detach().numpy() for p in params]
        grad, hess, tape = derivatives(P, x.detach().numpy(), dim)
        ctx.tape, ctx.P, ctx.dim = tape, P, dim
        return torch.from_numpy(grad), torch.from_numpy(hess)

    @staticmethod
    def backward(ctx, g_grad, g_hess):
        grads = backward(ctx.P, ctx.tape, np.ascontiguousarray(g_grad.numpy()), np.ascontiguousarray(g_hess.numpy()),
                         ctx.dim)
        return (None, None, *(torch.from_numpy(g) for g in grads))
