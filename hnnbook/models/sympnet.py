"""SympNets (Jin, Zhang, Zhu, Tang & Karniadakis 2020): networks that *are* symplectic maps,
trained to be the time-Δt flow of the data (paper §7, limitation (ii)).

A SympNet is a composition of modules, each a shear of one half of the state by a function of
the other half whose Jacobian is symmetric (the gradient of a scalar), so each module is exactly
symplectic whatever its weights:

- gradient module (G-SympNet): ``p <- p + Kᵀ diag(a) tanh(K q + b)`` (an "up" module), or the
  same with ``q`` and ``p`` exchanged ("low"); K is ``n x d``, so n(d + 2) parameters;
- linear module (LA-SympNet): ``m`` sublayers ``p <- p + S q`` / ``q <- q + S p`` alternately,
  with ``S = A + Aᵀ`` symmetric (A is ``d x d``, d² parameters), then a bias on both halves;
- activation module (LA-SympNet): ``p <- p + a ⊙ tanh(q)`` or its "low" twin (d parameters).

Ours follow Jin et al.'s reference code: up and low modules alternate, the first an "up"; A, K and
a are drawn from N(0, 0.01²), the biases start at zero, so a fresh network is near the identity
map. The activation is tanh (theirs: sigmoid), the book's one nonlinearity.

A SympNet has no vector field: it is rolled out by iterating its map
(:data:`hnnbook.integrators.LEARNED_MAP`) at the step it was trained on. It is trained on pairs
``(x_n, x_{n+1})`` of the same trajectories as the other models (:meth:`Dataset.pairs` with
``target="step"``), in difference form: it predicts ``(Φ̂(x) − x) / Δt`` against
``(x_{n+1} − x_n) / Δt``, the plain map MSE divided by Δt², so the loss is on the scale of the
other models' derivative MSE (our choice: the minimiser is the same).
"""

from __future__ import annotations

import torch
from torch import nn

from hnnbook import kinds
from hnnbook.models import autodiff, nplasympnet, npsympnet

#: Standard deviation of the initial A, K and a (Jin et al.'s reference code).
INIT_STD = 0.01


def _normal(shape, generator) -> nn.Parameter:
    return nn.Parameter(torch.randn(shape, generator=generator, dtype=torch.float64) * INIT_STD)


def _zeros(shape) -> nn.Parameter:
    return nn.Parameter(torch.zeros(shape, dtype=torch.float64))


def shear(q: torch.Tensor, p: torch.Tensor, up: bool, delta) -> tuple[torch.Tensor, torch.Tensor]:
    """``p += delta(q)`` (up) or ``q += delta(p)`` (low)."""
    return (q, p + delta(q)) if up else (q + delta(p), p)


def g_sympnet_map(params, x: torch.Tensor, dim: int) -> torch.Tensor:
    """The G-SympNet map on ``x = (q, p)``; ``params = [K_1, a_1, b_1, K_2, ...]``."""
    q, p = x[:, :dim], x[:, dim:]
    for i in range(0, len(params), 3):
        K, a, b = params[i:i + 3]
        q, p = shear(q, p, (i // 3) % 2 == 0, lambda z, K=K, a=a, b=b: (autodiff.tanh(z @ K.T + b) * a) @ K)
    return torch.cat([q, p], dim=1)


def _linear_module(params, q, p):
    *As, bq, bp = params
    for j, A in enumerate(As):
        q, p = shear(q, p, j % 2 == 0, lambda z, A=A: z @ (A + A.T))
    return q + bq, p + bp


def la_sympnet_map(params, x: torch.Tensor, dim: int, sublayers: tuple[int, ...]) -> torch.Tensor:
    """The LA-SympNet map: per layer ``l`` a linear module of ``sublayers[l]`` sublayers and an
    activation module, then a final linear module of ``sublayers[-1]`` sublayers.
    ``params`` per layer: ``A_1..A_m, b_q, b_p, a``; then the final module's ``A_1..A_m, b_q, b_p``."""
    q, p = x[:, :dim], x[:, dim:]
    i = 0
    for layer, m in enumerate(sublayers):
        q, p = _linear_module(params[i:i + m + 2], q, p)
        a = params[i + m + 2]
        q, p = shear(q, p, layer % 2 == 0, lambda z, a=a: autodiff.tanh(z) * a)
        i += m + 3
    q, p = _linear_module(params[i:], q, p)
    return torch.cat([q, p], dim=1)


class _SympNet(nn.Module):
    """What both SympNets share: a learned time-Δt map, trained on step pairs."""

    separable = False
    #: The training pairs (:meth:`hnnbook.data.Dataset.pairs`): states and their next states.
    target = "step"
    #: Rolled out by iterating the map (:data:`hnnbook.integrators.LEARNED_MAP`), never by a solver.
    is_map = True

    def __init__(self, dim: int, sizes: tuple[int, ...], dt: float | None):
        super().__init__()
        if dt is None or not dt > 0:
            raise ValueError(f"dt={dt!r} is invalid for a {self.kind}: allowed the data's step (> 0), "
                             "the step its map is trained on")
        self.dim, self.sizes, self.dt = dim, tuple(sizes), float(dt)

    def _add(self, name: str, param: nn.Parameter):
        # Registered on the model itself, in the order the map reads them (``parameters()`` order).
        self.register_parameter(name, param)

    def _map(self, params, x):
        raise NotImplementedError

    def flow_map(self, x: torch.Tensor) -> torch.Tensor:
        """Φ̂(x): the state one step Δt later."""
        return self._map(list(self.parameters()), x)

    def vector_field(self, x: torch.Tensor) -> torch.Tensor:
        raise TypeError(f"a {self.kind} learns the time-{self.dt} map and has no vector field: roll it out "
                        "with hnnbook.integrators.LEARNED_MAP")

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.flow_map(x)

    def _predict(self, params, x):
        return (self._map(params, x) - x) / self.dt

    def kernel(self):
        """``(loss_and_grad, forward)`` by autograd (:mod:`hnnbook.models.autodiff`), in difference form."""
        return autodiff.torch_kernel(self._predict)

    def numpy_kernel(self):
        return autodiff.numpy_kernel(self._predict)

    def widths(self) -> dict[str, list[int]]:
        return {kinds.get(self.kind).sizes: list(self.sizes)}


class GSympNet(_SympNet):
    """A G-SympNet: one gradient module per entry of ``module_widths`` (its width n), alternately up and low."""

    kind = "g_sympnet"
    #: 2: ``a`` folded into K in the forward product, ``∂K``'s batch sums fused into the backward
    #: pass, the batch in row blocks (:data:`hnnbook.models.npsympnet.ROW_BLOCK`); 3: tanh built from
    #: NumPy's vectorised exp (``np.tanh`` is scalar without AVX-512); 4: tanh one compiled pass
    #: with its own exp (:mod:`hnnbook.models.nptanh`; NumPy's exp is scalar without AVX-512 too).
    kernel_revision = 4

    def __init__(self, dim: int, *, module_widths: tuple[int, ...], generator: torch.Generator,
                 dt: float | None = None):
        super().__init__(dim, module_widths, dt)
        for i, n in enumerate(module_widths):
            self._add(f"m{i}_K", _normal((n, dim), generator))
            self._add(f"m{i}_a", _normal((n,), generator))
            self._add(f"m{i}_b", _zeros((n,)))

    def _map(self, params, x):
        return g_sympnet_map(params, x, self.dim)

    def numpy_kernel(self):
        """The closed-form gradient of :mod:`hnnbook.models.npsympnet` (the CPU training path)."""
        ws, dim, dt = npsympnet.GWorkspace(self.dim, self.sizes), self.dim, self.dt

        def loss_and_grad(P, G, x, y):
            return npsympnet.g_loss_and_grad(P, G, x, y, dim, dt, ws)

        def forward(P, x):
            return (npsympnet.g_forward(P, x, dim, ws) - x) / dt

        return loss_and_grad, forward

    def numpy_map(self):
        """Φ̂ on NumPy states by :func:`hnnbook.models.npsympnet.g_forward`, on a copy of the weights."""
        P, ws, dim = [p.detach().numpy().copy() for p in self.parameters()], npsympnet.GWorkspace(self.dim, self.sizes), self.dim
        return lambda x: npsympnet.g_forward(P, x, dim, ws)


class LASympNet(_SympNet):
    """An LA-SympNet: per entry m of ``sublayer_counts``, a linear module of m sublayers and an
    activation module, then a final linear module of ``sublayer_counts[-1]`` sublayers."""

    kind = "la_sympnet"
    #: 3: the compiled map and reverse pass on every row at once, NumPy's tanh between segments
    #: (2 ran them row by row with the C library's tanh; 1 was autograd through NumPy's tanh);
    #: 4: the compiled tanh of :mod:`hnnbook.models.nptanh` between segments.
    kernel_revision = 4

    def __init__(self, dim: int, *, sublayer_counts: tuple[int, ...], generator: torch.Generator,
                 dt: float | None = None):
        super().__init__(dim, sublayer_counts, dt)
        for i, m in enumerate((*sublayer_counts, sublayer_counts[-1])):
            for j in range(m):
                self._add(f"l{i}_A{j}", _normal((dim, dim), generator))
            self._add(f"l{i}_bq", _zeros((dim,)))
            self._add(f"l{i}_bp", _zeros((dim,)))
            if i < len(sublayer_counts):
                self._add(f"l{i}_a", _normal((dim,), generator))

    def _map(self, params, x):
        return la_sympnet_map(params, x, self.dim, self.sizes)

    def numpy_kernel(self):
        """The compiled map and reverse pass of :class:`hnnbook.models.nplasympnet.LAKernel`
        (the CPU training path; autograd's dispatch is most of its step at these sizes)."""
        k = nplasympnet.LAKernel(self.dim, self.sizes, self.dt)
        return k.loss_and_grad, k.forward

    def numpy_map(self):
        """Φ̂ on NumPy states by :meth:`hnnbook.models.nplasympnet.LAKernel.flow_map`, on a copy of the weights."""
        k, theta = nplasympnet.LAKernel(self.dim, self.sizes, self.dt), torch.cat(
            [p.detach().reshape(-1) for p in self.parameters()]).numpy().copy()
        return lambda x: k.flow_map(theta, x)


def g_count(dim: int, module_widths: tuple[int, ...]) -> int:
    """Parameters of a G-SympNet: n(d + 2) per module."""
    return sum(n * (dim + 2) for n in module_widths)


def la_count(dim: int, sublayer_counts: tuple[int, ...]) -> int:
    """Parameters of an LA-SympNet: m d² + 2d per linear module, d per activation module."""
    return sum(m * dim * dim + 3 * dim for m in sublayer_counts) + sublayer_counts[-1] * dim * dim + 2 * dim


def g_matched_width(target: int, dim: int, modules: int) -> int:
    """The width n whose ``modules`` gradient modules come closest to ``target`` parameters."""
    return max(1, round(target / (modules * (dim + 2))))
