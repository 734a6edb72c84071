"""The numerics version guards the store key: golden values of every model kind's short training
and every integrator's short rollout.

The store keys results on their config and ``hnnbook.store.NUMERICS``, not on the source text,
so a refactor keeps every artifact. This test is what makes that safe: a change that moves the
arithmetic beyond round-off fails it, until ``NUMERICS`` is bumped, the golden file regenerated
(``python tests/test_numerics.py --write``) and the store regenerated
(``python -m hnnbook reproduce --jobs 2 --prune``).

Tolerance: relative 1e-9 (absolute 1e-13 for values near zero). Round-off between CPUs, BLAS
kernels and NumPy's dispatch levels moves these values by at most ~1e-14 relative (three epochs
and 100-step rollouts are too short for it to grow; ``hnnbook.reproduction`` measured the
training's growth), while a changed formula, constant or order of operations that is more than
round-off moves them by far more.
"""

import json
import sys
from pathlib import Path

import numpy as np
import torch

from hnnbook import config as C
from hnnbook import integrators, metrics, models, store, systems, training
from hnnbook.data import generate

GOLDEN = Path(__file__).with_name("numerics_golden.json")
RTOL, ATOL = 1e-9, 1e-13


def compute() -> dict:
    """The golden quantities, as flat lists of floats."""
    out = {}
    for system in ("pendulum", "kepler", "henon_heiles"):
        d = generate(C.DataConfig(system=system, n_trajectories=12, t_end=1.0))
        out[f"data/{system}"] = d.trajectories[:, -1].ravel().tolist()
    data = generate(C.DataConfig(n_trajectories=20, t_end=2.0))
    x_probe = torch.tensor([[0.3, -0.2], [-0.7, 0.5], [1.1, 0.05]], dtype=torch.float64)
    trained = {}
    hiddens = {"separable_hnn": (45, 45, 45), "g_sympnet": (40, 30, 20), "la_sympnet": (4, 3)}
    for kind in C.MODEL_KINDS:
        hidden = hiddens.get(kind, (64, 64, 64))
        t = training.train(data, C.ModelConfig.of(kind, hidden),
                           C.TrainConfig(epochs=3, batch_size=256, seed=7))
        trained[kind] = t.model
        out[f"train/{kind}/history"] = t.history.ravel().tolist()
        with torch.no_grad():  # a SympNet's field is its map: the state one step later
            field = t.model.flow_map if getattr(t.model, "is_map", False) else t.model.vector_field
            out[f"train/{kind}/field"] = field(x_probe).ravel().tolist()
        eager = training.train(data, C.ModelConfig.of(kind, hidden),
                               C.TrainConfig(epochs=2, batch_size=256, seed=7, engine="torch"))
        out[f"train/{kind}/torch_engine_history"] = eager.history.ravel().tolist()
    pend = systems.get("pendulum")
    x0 = torch.tensor([[0.5, 0.0], [1.0, 0.3], [-0.2, 0.9]], dtype=torch.float64)
    idx = metrics.horizon_indices((0.5, 1.0), 0.05)
    ref = integrators.integrate(pend, x0, dt=0.05, n_steps=20, method=integrators.RK4_METHOD).states.numpy()
    for method in integrators.METHODS:
        for name, dyn in (("true", pend), ("hnn", models.fast(trained["hnn"])),
                          ("separable_hnn", models.fast(trained["separable_hnn"]))):
            if method.needs_separable and not dyn.separable:
                continue
            traj = integrators.integrate(dyn, x0, dt=0.05, n_steps=20, method=method).states.numpy()
            e = pend.hamiltonian(torch.from_numpy(traj)).numpy()
            out[f"rollout/{method.name}/{name}"] = traj[-1].ravel().tolist()
            out[f"metrics/{method.name}/{name}"] = np.concatenate(
                [metrics.max_energy_drift(e, idx).ravel(), metrics.trajectory_mse(traj, ref, idx).ravel()]).tolist()
    return out


def test_numerics_version_matches_the_golden_values():
    """The arithmetic of data, training, models, integrators and metrics equals the golden values
    recorded for the current ``NUMERICS`` version (bump it when this fails for a real change)."""
    golden = json.loads(GOLDEN.read_text())
    assert golden["numerics"] == store.NUMERICS, (
        f"tests/numerics_golden.json is for NUMERICS={golden['numerics']}, the code says {store.NUMERICS}: "
        "regenerate it with `python tests/test_numerics.py --write`")
    now = compute()
    assert sorted(now) == sorted(golden["values"]), "the set of golden quantities changed"
    bad = []
    for k, v in golden["values"].items():
        a, b = np.array(now[k]), np.array(v)
        if a.shape != b.shape or not np.allclose(a, b, rtol=RTOL, atol=ATOL):
            err = np.max(np.abs(a - b) / np.maximum(np.abs(b), ATOL)) if a.shape == b.shape else np.inf
            bad.append(f"{k} (max relative difference {err:.1e})")
    assert not bad, ("the numerics changed beyond round-off: " + ", ".join(bad) +
                     f". If intended, bump hnnbook.store.NUMERICS (now {store.NUMERICS}), run "
                     "`python tests/test_numerics.py --write` and `python -m hnnbook reproduce --jobs 2 --prune`")


if __name__ == "__main__":
    if sys.argv[1:] != ["--write"]:
        sys.exit("usage: python tests/test_numerics.py --write")
    GOLDEN.write_text(json.dumps({"numerics": store.NUMERICS, "values": compute()}, indent=0) + "\n")
    print(f"wrote {GOLDEN}")
