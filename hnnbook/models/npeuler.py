"""The LNN's Euler–Lagrange solve, its loss and their gradient in closed form, in NumPy: the
step between its derivatives and their backward pass (:mod:`hnnbook.models.nplnn`) in the CPU
training path, the arithmetic of :func:`hnnbook.models.lnn.euler_lagrange` without autograd.

From ∂L̂/∂x ``(B, 2d)`` and ∂²L̂/∂q̇∂x ``(B, d, 2d)`` the field is ``(q̇, q̈)`` with
``M q̈ = rhs``, ``M = ∂²L̂/∂q̇²``, ``rhs = ∂L̂/∂q − (∂²L̂/∂q̇∂q) q̇``, guarded where M is near
singular (the guard g of :mod:`hnnbook.models.lnn`). The loss is the protocol's, ``mean ‖(q̇, q̈) −
y‖²``; what these passes return are its cotangents on the two derivative arrays, for
:func:`hnnbook.models.nplnn.backward`.

- :func:`el1_loss` (kernel revision 5): one degree of freedom, ``q̈ = m rhs / max(m², g²)``, in
  ``euler_lagrange``'s order (the same bits for the field).
- :func:`eln_loss` (kernel revision 6): d > 1, where ``euler_lagrange`` takes LAPACK's
  ``eigvalsh``, ``solve`` and ``eigh`` on (B, d, d) batches by autograd. Here each row's M (its
  lower triangle, as ``eigh`` reads it) is diagonalised by Jacobi rotations; a row whose every
  |λ| is at least g is solved with the whole M by Gaussian elimination with partial pivoting,
  with ``w = M⁻ᵀ ∂/∂q̈``, ``∂/∂rhs = w`` and ``∂/∂M = −w q̈ᵀ``; any other is
  ``V diag(λ / max(λ², g²)) Vᵀ rhs``, its cotangent on M by the divided differences of that
  function of the eigenvalues (Daleckii–Krein). Round-off only, against LAPACK's.
"""

from __future__ import annotations

import numpy as np

from hnnbook.models import nplnn
from hnnbook.models.npkernels import jit


@jit
def el1_loss(grad, hess, x, y, guard, scale, g_grad, g_hess):
    """At one degree of freedom: the Euler–Lagrange field's squared error ``Σ ‖(q̇, q̈) − y‖²`` and
    its cotangents ``g_grad = ∂/∂(∂L̂/∂x)``, ``g_hess = ∂/∂(∂²L̂/∂q̇∂x)`` times ``scale``.

    ``q̈ = m rhs / max(m², g²)`` with ``m = ∂²L̂/∂q̇²``, ``rhs = ∂L̂/∂q − (∂²L̂/∂q̇∂q) q̇`` and
    ``g = guard``, the arithmetic of :func:`hnnbook.models.lnn.euler_lagrange` at ``dim == 1`` in its
    order (so the field's bits are the same); the gradient passes through ``m²`` where
    ``m² >= g²``, as ``torch.clamp``'s does."""
    gg = guard * guard
    total = 0.0
    for i in range(x.shape[0]):
        v = x[i, 1]
        c, m = hess[i, 0, 0], hess[i, 0, 1]
        rhs = grad[i, 0] - c * v
        mm = m * m
        live = mm >= gg
        D = mm if live else gg
        acc = (m * rhs) / D
        r0, r1 = v - y[i, 0], acc - y[i, 1]
        total += r0 * r0 + r1 * r1
        t = (scale * r1) / D  # ∂/∂(m rhs)
        drhs = t * m
        dm = t * rhs
        if live:
            dm -= t * acc * (2.0 * m)  # through D = m²: ∂acc/∂D = −acc / D
        g_grad[i, 0], g_grad[i, 1] = drhs, 0.0
        g_hess[i, 0, 0], g_hess[i, 0, 1] = -drhs * v, dm
    return total


@jit
def _lu_solve(A, b, out):
    """``out = A⁻¹ b`` for a small square ``A`` by Gaussian elimination with partial pivoting
    (``A`` and ``b`` are overwritten)."""
    d = A.shape[0]
    for k in range(d):
        p = k
        for i in range(k + 1, d):
            if abs(A[i, k]) > abs(A[p, k]):
                p = i
        if p != k:
            for j in range(d):
                A[k, j], A[p, j] = A[p, j], A[k, j]
            b[k], b[p] = b[p], b[k]
        for i in range(k + 1, d):
            f = A[i, k] / A[k, k]
            for j in range(k + 1, d):
                A[i, j] -= f * A[k, j]
            b[i] -= f * b[k]
    for i in range(d - 1, -1, -1):
        s = b[i]
        for j in range(i + 1, d):
            s -= A[i, j] * out[j]
        out[i] = s / A[i, i]


@jit
def _eigh(S, lam, V):
    """Eigenvalues ``lam`` and eigenvectors (the columns of ``V``) of the small symmetric ``S``
    (overwritten) by cyclic Jacobi rotations, to the last bits of its off-diagonal."""
    d = S.shape[0]
    for a in range(d):
        for b in range(d):
            V[a, b] = 1.0 if a == b else 0.0
    for _ in range(64):
        off, diag = 0.0, 0.0
        for a in range(d):
            diag += S[a, a] * S[a, a]
            for b in range(a + 1, d):
                off += S[a, b] * S[a, b]
        if off <= 1e-36 * diag or off == 0.0:
            break
        for p in range(d - 1):
            for q in range(p + 1, d):
                if S[p, q] == 0.0:
                    continue
                theta = (S[q, q] - S[p, p]) / (2.0 * S[p, q])
                t = 1.0 / (abs(theta) + np.sqrt(theta * theta + 1.0))
                if theta < 0.0:
                    t = -t
                c = 1.0 / np.sqrt(t * t + 1.0)
                s = t * c
                for k in range(d):  # S P, then Pᵀ (S P), then V P
                    skp, skq = S[k, p], S[k, q]
                    S[k, p], S[k, q] = c * skp - s * skq, s * skp + c * skq
                for k in range(d):
                    spk, sqk = S[p, k], S[q, k]
                    S[p, k], S[q, k] = c * spk - s * sqk, s * spk + c * sqk
                for k in range(d):
                    vkp, vkq = V[k, p], V[k, q]
                    V[k, p], V[k, q] = c * vkp - s * vkq, s * vkp + c * vkq
    for a in range(d):
        lam[a] = S[a, a]


@jit
def _phi(lam, gg):
    """The guarded inverse of one eigenvalue, ``λ / max(λ², g²)``, and its derivative."""
    D = lam * lam
    if D >= gg:
        return lam / D, -1.0 / D
    return lam / gg, 1.0 / gg


@jit
def eln_loss(grad, hess, x, y, guard, scale, g_grad, g_hess):
    """At d degrees of freedom: :func:`el1_loss`'s sum and cotangents. A row whose every
    |eigenvalue| of M (its lower triangle) is at least the guard is solved with the whole M; any
    other by ``V diag(λ / max(λ², g²)) Vᵀ``, its cotangent on M by the divided differences of
    that function of the eigenvalues (the derivative of a function of a symmetric matrix), on
    M's lower triangle, the part ``eigh`` reads."""
    B, d = x.shape[0], x.shape[1] // 2
    gg = guard * guard
    A, S, V = np.empty((d, d)), np.empty((d, d)), np.empty((d, d))
    W = np.empty((10, d))  # rows: rhs, ∂/∂q̈, q̈, w, λ, φ(λ), φ'(λ), Vᵀ rhs, Vᵀ ∂/∂q̈, a solve's right side
    rhs, b, acc, wv, lam, ph, dph, u, be, t = W[0], W[1], W[2], W[3], W[4], W[5], W[6], W[7], W[8], W[9]
    total = 0.0
    for i in range(B):
        for j in range(d):
            s = grad[i, j]
            for k in range(d):
                s -= hess[i, j, k] * x[i, d + k]
                S[j, k] = hess[i, max(j, k), d + min(j, k)]
            rhs[j] = s
        _eigh(S, lam, V)
        ok = True
        for j in range(d):
            ok = ok and abs(lam[j]) >= guard
        if ok:
            for j in range(d):
                for k in range(d):
                    A[j, k] = hess[i, j, d + k]
            t[:] = rhs  # the solve overwrites its right side
            _lu_solve(A, t, acc)
        else:
            for j in range(d):
                ph[j], dph[j] = _phi(lam[j], gg)
            for j in range(d):
                u[j] = 0.0
                for k in range(d):
                    u[j] += V[k, j] * rhs[k]
            for j in range(d):
                acc[j] = 0.0
                for k in range(d):
                    acc[j] += V[j, k] * (ph[k] * u[k])
        for j in range(d):
            r0 = x[i, d + j] - y[i, j]
            r1 = acc[j] - y[i, d + j]
            total += r0 * r0 + r1 * r1
            b[j] = scale * r1
        for j in range(2 * d):
            g_grad[i, j] = 0.0
        if ok:
            for j in range(d):
                for k in range(d):
                    A[j, k] = hess[i, k, d + j]  # Mᵀ
            t[:] = b
            _lu_solve(A, t, wv)
            for j in range(d):
                for k in range(d):
                    g_hess[i, j, d + k] = -wv[j] * acc[k]  # ∂/∂M = −w q̈ᵀ
        else:
            for j in range(d):
                be[j] = 0.0
                for k in range(d):
                    be[j] += V[k, j] * b[k]
            for j in range(d):  # w = V diag(φ) Vᵀ b
                wv[j] = 0.0
                for k in range(d):
                    wv[j] += V[j, k] * (ph[k] * be[k])
            for a in range(d):  # Vᵀ (∂/∂M) V = Φ ∘ (Vᵀ b)(Vᵀ rhs)ᵀ, in A
                for c in range(d):
                    la, lc = lam[a], lam[c]
                    if a == c or abs(la - lc) <= 1e-9 * max(abs(la), abs(lc)):
                        f = 0.5 * (dph[a] + dph[c])
                    else:
                        f = (ph[a] - ph[c]) / (la - lc)
                    A[a, c] = f * be[a] * u[c]
            for j in range(d):
                for k in range(d):
                    s = 0.0
                    for a in range(d):
                        for c in range(d):
                            s += V[j, a] * A[a, c] * V[k, c]
                    S[j, k] = s
            for j in range(d):
                for k in range(d):
                    g_hess[i, j, d + k] = (S[j, k] + S[k, j] if j > k else S[j, j] if j == k else 0.0)
        for j in range(d):
            g_grad[i, j] = wv[j]  # ∂/∂rhs
            for k in range(d):
                g_hess[i, j, k] = -wv[j] * x[i, d + k]  # rhs = ∂L̂/∂q − C q̇
    return total


def el_loss(grad, hess, x, y, guard: float, scale: float, g_grad, g_hess) -> float:
    """The Euler–Lagrange field's squared error and its cotangents (times ``scale``) into
    ``g_grad``, ``g_hess``, for any d: :func:`el1_loss` at one degree of freedom, :func:`eln_loss`
    at more."""
    return (el1_loss if x.shape[1] == 2 else eln_loss)(grad, hess, x, y, guard, scale, g_grad, g_hess)


def loss_and_grad(P, G, x, y, guard: float, ws: nplnn.Workspace) -> float:
    """The LNN's training loss ``mean ‖(q̇, q̈) − y‖²``, with its gradient written into ``G``
    (``P``'s layout): :func:`hnnbook.models.nplnn.derivatives`, :func:`el_loss`,
    :func:`hnnbook.models.nplnn.backward`; no autograd."""
    B, d = x.shape[0], x.shape[1] // 2
    grad, hess, tape = nplnn.derivatives(P, x, d, ws)
    g_grad, g_hess = ws.get("el_grad", (B, 2 * d)), ws.get("el_hess", (B, d, 2 * d))
    total = el_loss(grad, hess, x, y, guard, 2.0 / B, g_grad, g_hess)
    for g, o in zip(G, nplnn.backward(P, tape, g_grad, g_hess, d), strict=True):
        g[...] = o
    return total / B
