"""hnnbook.experiments.skeleton: the evaluation every experiment shares."""

import numpy as np
import pytest
import torch

from hnnbook import config, systems
from hnnbook.experiments import skeleton


def test_evaluations_run_on_one_thread(tmp_path):
    """Defect 13: an evaluated result is computed on one torch and one BLAS thread, like training,
    so a hit equals a fresh computation whatever the machine's core count."""
    from threadpoolctl import threadpool_info

    seen = []

    def compute():
        seen.append((torch.get_num_threads(), {i["num_threads"] for i in threadpool_info() if i["user_api"] == "blas"}))
        return {"x": torch.ones(3).numpy()}

    torch.set_num_threads(2)
    skeleton.evaluate("pendulum", config.ExperimentConfig(), {}, compute, tmp_path)
    assert seen == [(1, {1})]


class _BlowUp:
    """A learned field gone wrong: ẋ = 5x leaves |x| < 10³ at t ≈ ln(10³/|x0|)/5, between T = 0.5 and 2."""

    separable = False

    @staticmethod
    def vector_field(x):
        return 5.0 * x


def test_a_diverging_pendulum_rollout_is_reported_and_excluded():
    """The pendulum evaluation (HeldOut.score) reports a divergence with its time, masks the
    metrics from then on, and the tables count it instead of showing a silent NaN."""
    from hnnbook.analyses.tables import divergence_table, per_seed

    held = skeleton.HeldOut.of(config.ExperimentConfig(horizons=(0.5, 2.0)))
    r = held.score(_BlowUp())
    n = len(held.x0)
    assert np.isfinite(r.diverged).all() and ((r.diverged > 0.5) & (r.diverged < 2.0)).all()
    assert np.isfinite(r.drift[:, 0]).all() and np.isnan(r.drift[:, 1]).all() and np.isnan(r.mse[:, 1]).all()
    ok = held.score(systems.Pendulum())  # the truth never diverges
    assert np.isinf(ok.diverged).all() and np.isfinite(ok.drift).all()
    res = skeleton.Result(None, {"diverged_x": r.diverged[None], "diverged_y": ok.diverged[None],
                                 "drift_x": r.drift[None], "mse_x": r.mse[None],
                                 "drift_y": ok.drift[None], "mse_y": ok.mse[None]})
    table = divergence_table(res, {"x": "blow-up", "y": "truth"}, "test")
    assert table.rows[0][2] == str(n) and table.rows[1][2] == "0" and table.rows[1][3] == "—"
    # a seed's mean skips its diverged trajectories; only an all-diverged seed is NaN
    m = np.stack([ok.drift, np.where(np.arange(n)[:, None] < 3, np.nan, ok.drift)])
    assert np.allclose(per_seed(m)[1], ok.drift[3:].mean(0)) and np.isnan(per_seed(r.drift[None])[0, 1])


def test_a_run_is_read_through_its_declared_layout():
    """Result.rollout maps stored arrays to typed fields by the experiment's layout; an unknown
    run is refused naming the runs there are; a field the experiment does not keep is None."""
    a = {"drift_hnn": np.ones((2, 3, 1)), "mse_hnn": np.zeros((2, 3, 1)), "diverged_hnn": np.full((2, 3), np.inf),
         "energy_hnn": np.arange(4.0).reshape(2, 2)}
    hh = skeleton.Result(None, a, {"running_drift": "energy"})
    assert hh.runs == ["hnn"] and hh.rollout("hnn").running_drift is a["energy_hnn"]
    assert hh.rollout("hnn").energy is None and hh.rollout("hnn").valid is None
    kep = skeleton.Result(None, a, {"energy": "energy"})
    assert kep.rollout("hnn").energy is a["energy_hnn"] and kep.rollout("hnn").running_drift is None
    with pytest.raises(KeyError, match="run='mlp' is not in this result: allowed 'hnn'"):
        hh.rollout("mlp")


def test_score_keeps_the_solvers_evaluation_count():
    held = skeleton.HeldOut.of(config.ExperimentConfig(horizons=(0.5,)))
    from hnnbook import integrators
    assert held.score(systems.Pendulum()).evals_per_step == 4
    im = held.score(systems.Pendulum(), integrators.ImplicitMidpoint()).evals_per_step
    assert 2 < im < 10


@pytest.mark.parametrize("kind, method", [("hnn", "rk4"), ("mlp", "rk4"), ("separable_hnn", "verlet"),
                                          ("hnn", "tao"), ("hnn", "implicit_midpoint")])
def test_seeds_rolled_out_together_score_the_bits_of_one_by_one(kind, method, monkeypatch):
    """``score_seeds`` rolls a run's seeds out as one stacked batch where the method steps each
    row by itself (not implicit midpoint, whose iterations stop on the whole batch): every array
    of every seed is the one-by-one rollout's bit for bit, a seed that diverges included."""
    from hnnbook import integrators, models
    from hnnbook.models import inference

    methods = {"rk4": integrators.RK4_METHOD, "verlet": integrators.VERLET, "tao": integrators.Tao(),
               "implicit_midpoint": integrators.ImplicitMidpoint()}
    held = skeleton.HeldOut.of(config.ExperimentConfig(horizons=(0.5, 2.0)))
    ms = [models.build(config.ModelConfig(kind=kind), 1, generator=torch.Generator().manual_seed(s)) for s in range(3)]
    poisoned = method != "implicit_midpoint"  # which does not converge on NaN, stacked or not
    with torch.no_grad():  # seed 1's field is NaN from the first step: its rows must not reach the others
        list(ms[1].parameters())[0][0, 0] = float("nan") if poisoned else list(ms[1].parameters())[0][0, 0]
    seen = []
    stack = inference.stack
    monkeypatch.setattr(inference, "stack", lambda ml: seen.append(stack(ml)) or seen[-1])
    stacked, together = held.score_seeds(ms, methods[method])
    apart = [held.score(m, methods[method]) for m in ms]
    assert [f is not None for f in seen] == ([True] if poisoned else [])
    assert (together[1].diverged == held.dt).all() == poisoned and np.isinf(together[0].diverged).all()
    for t, a in zip(together, apart, strict=True):
        for f in ("traj", "energy", "first", "drift", "mse", "diverged"):
            assert np.array_equal(getattr(t, f), getattr(a, f), equal_nan=True), f
        assert t.evals_per_step == a.evals_per_step
    assert np.array_equal(stacked["mse"], np.stack([a.mse for a in apart]), equal_nan=True)


def test_older_inference_names_the_results_of_each_earlier_revision(tmp_path):
    """A result sidecar without ``inference_revision`` (written before it was recorded) is
    revision 1: one note naming those results; none for a result of the current revision."""
    import json

    from hnnbook.experiments import skeleton
    from hnnbook.models import inference

    folder = tmp_path / "results"
    folder.mkdir()
    for i, meta in enumerate([{"what": "pendulum"}, {"what": "kepler", "inference_revision": 1},
                              {"what": "separable", "inference_revision": inference.REVISION}]):
        (folder / f"r{i}.json").write_text(json.dumps(meta))
    (line,) = skeleton.older_inference(sorted(folder.glob("*.json")))
    assert f"2 result(s) computed at inference revision 1 (now {inference.REVISION}): kepler, pendulum;" in line
    assert skeleton.older_inference([folder / "r2.json"]) == []
