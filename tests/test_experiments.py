"""hnnbook.experiments: each experiment's own computations, on cases with known answers, and the registry."""

import numpy as np
import torch

from hnnbook import systems
from hnnbook.experiments import pendulum, registry


class _TruePendulumAsModel:
    """The true H in the learned-Hamiltonian interface, for the grid metrics."""

    def hamiltonian(self, x):
        return systems.Pendulum().hamiltonian(x)

    def grad_hamiltonian(self, x):
        return torch.cat([torch.sin(x[:, :1]), x[:, 1:]], 1)


def test_grid_errors_of_true_h_against_itself_are_zero():
    """Ĥ = H gives zero RMSE, L∞ and gradient error, and a zero mixed derivative."""
    out = pendulum.hamiltonian_grid(systems.Pendulum(), [_TruePendulumAsModel()], 1.0)
    for k in ("h_rmse", "h_linf", "grad_err_mean", "mixed_abs_mean"):
        assert out[k][0] < 1e-14, k
    assert abs(out["hpp_abs_mean"][0] - 1.0) < 1e-12


def test_the_registry_lists_every_stored_experiment_by_its_result_name():
    """Each experiment module registers its experiments (an Experiment value: name, preset, jobs,
    run); the registry, found by importing every module of the package, and verify read these, not a
    hand-kept list; an unknown name is refused naming the allowed ones."""
    import pytest

    from hnnbook import experiments

    assert list(registry.EXPERIMENTS) == ["baselines_pendulum", "baselines_kepler", "baselines_double_pendulum_regular",
                                          "baselines_double_pendulum_chaotic", "ladder_pendulum", "ladder_henon_heiles",
                                          "ladder_kepler", "chaos", "data_draws", "kepler_draws", "double_pendulum",
                                          "henon_heiles", "integrator_grid", "kepler", "pendulum", "roundoff",
                                          "sample_efficiency", "separable"]
    for name, exp in registry.EXPERIMENTS.items():
        assert exp.name == name and exp.version >= 1 and (exp.jobs(exp.preset()) or name == "chaos")
    with pytest.raises(KeyError, match=r"experiment='nope' is invalid: allowed one of \('baselines_pendulum', "):
        registry.get("nope")
    # every stored model and result is expected once: (models of all experiments, deduplicated) + one per result
    arts = registry.expected_artifacts()
    assert len({a[2] for a in arts}) == len(arts)
    assert sum(a[1].endswith(" results") for a in arts) == len(registry.EXPERIMENTS)
    assert experiments.pendulum is pendulum


def test_grid_flags_come_from_the_methods_declarations():
    """The integrator grid's symplectic / extended / diagnostic flags are what its methods declare:
    Verlet is the diagnostic on a non-separable model and symplectic on a separable one."""
    from hnnbook import integrators
    from hnnbook.experiments import integrator_grid as G

    class Model:
        def __init__(self, separable):
            self.separable = separable

    assert G.method_for("verlet", Model(False)) is integrators.VERLET_DIAGNOSTIC
    assert G.method_for("verlet", Model(True)) is integrators.VERLET and integrators.VERLET.symplectic
    assert G.method_for("tao", Model(False)).symplectic_extended and not G.method_for("tao", Model(False)).symplectic
    assert G.method_for("implicit_midpoint", Model(False)).symplectic


def test_fresh_initial_conditions_lie_in_the_training_range_or_are_refused():
    """The data-draw ensemble's fresh set holds only initial conditions within the draw's training
    energies; a range too narrow for the pool is one error naming the field."""
    import pytest

    from hnnbook import config as C
    from hnnbook.experiments import data_draws, ensemble

    cfg = C.DrawsConfig(fresh=200)
    x = ensemble.fresh_set(cfg.fresh, cfg.fresh_seed, C.DataConfig(), (0.1, 0.5))
    h = systems.Pendulum().hamiltonian(x).numpy()
    assert x.shape == (200, 2) and h.min() >= 0.1 and h.max() <= 0.5
    assert torch.equal(x, ensemble.fresh_set(cfg.fresh, cfg.fresh_seed, C.DataConfig(), (0.1, 0.5)))  # seeded by the config
    with pytest.raises(ValueError, match="DrawsConfig.fresh=200 is invalid here"):
        ensemble.fresh_set(cfg.fresh, cfg.fresh_seed, C.DataConfig(), (0.1, 0.1001))
    assert [d.data.seed for d in map(lambda s: data_draws.draw(cfg, s), cfg.data_seeds)] == [0, 1, 2, 3, 4]


def test_the_kepler_ensemble_scores_angular_momentum_on_test_and_fresh_orbits(tmp_path):
    """Issue 29, item 4: Kepler's data-draw ensemble (a tiny one: 2 draws, 1 seed, 2 epochs, 20 fresh
    orbits) holds what the pendulum's does and the angular-momentum drift: per test orbit, equal to
    ``max ||L(t) - L(0)||`` of the model's own rollout, and on the fresh set its mean over orbits;
    its first draw's models are the Kepler experiment's (the same store keys)."""
    import dataclasses

    from hnnbook import config as C
    from hnnbook.experiments import data_draws
    from hnnbook.experiments.skeleton import HeldOut, by_kind_seed, train_all
    from hnnbook.experiments.trained import experiment_jobs

    k = C.kepler()
    k = dataclasses.replace(k, data=dataclasses.replace(k.data, n_trajectories=20, t_end=1.0), seeds=(42,),
                            train=dataclasses.replace(k.train, epochs=2), horizons=(0.5, 1.0))
    cfg = dataclasses.replace(C.kepler_draws(), experiment=k, data_seeds=(0, 1), fresh=20)
    assert C.kepler_draws().experiment == C.kepler() and C.kepler_draws().data_seeds == (0, 1, 2, 3, 4)
    assert set(experiment_jobs(k)) <= set(data_draws.jobs(cfg))
    res = data_draws.KEPLER.run(cfg, root=tmp_path, progress=False)
    assert res["test_dL"].shape == res["test_drift"].shape == (2, 2, 1, len(res["h0_test"][0]), 2)
    assert res["fresh_dL"].shape == res["fresh_drift"].shape == (2, 2, 1, 2)
    models = by_kind_seed({j: m for j, m in train_all(experiment_jobs(k), tmp_path, False).items()})
    ts = HeldOut.of(k)
    direct = ts.angular_drift(ts.score(models["hnn", 42].model))
    np.testing.assert_array_equal(res["test_dL"][0, 1, 0], direct)
    assert np.all(np.nan_to_num(res["test_dL"], nan=1.0) > 0)


def test_the_double_pendulum_experiment_rolls_every_model_out_by_every_method_in_each_band(tmp_path):
    """A tiny run (2 epochs, 1 seed, T = 1): per band and run the arrays the chapter reads, Verlet only
    for the separable HNN, and each method's own count of field evaluations per step."""
    import dataclasses

    from hnnbook import config as C
    from hnnbook.experiments import double_pendulum

    def tiny(band):
        cfg = C.double_pendulum(band)
        return dataclasses.replace(cfg, data=dataclasses.replace(cfg.data, n_trajectories=20, t_end=1.0),
                                   train=dataclasses.replace(cfg.train, epochs=2), seeds=(42,), horizons=(0.5, 1.0))

    cfg = C.BandsConfig(bands=(tiny("regular"), tiny("chaotic")), labels=("regular", "chaotic"))
    res = double_pendulum.run(cfg, root=tmp_path, progress=False)
    runs = [str(r) for r in res["runs"]]
    assert runs.count("separable_hnn_verlet") == 1 and not any(r.endswith("_verlet") and "separable" not in r
                                                                  for r in runs)
    assert len(runs) == 3 * 3 + 1
    for band, (lo, hi) in (("regular", (-2.5, -2.0)), ("chaotic", (-1.0, -0.5))):
        h0 = res[f"{band}__h0"]
        assert lo - 1e-9 <= h0.min() and h0.max() <= hi + 1e-9
        assert res[f"{band}__drift_hnn_rk4"].shape == (1, len(h0), 2)
        assert float(res[f"{band}__evals_hnn_rk4"]) == 4 and float(res[f"{band}__evals_separable_hnn_verlet"]) < 4
        assert (res[f"{band}__valid_mlp_rk4"] <= 1.0 + 1e-9).all()


def test_the_baselines_experiment_rolls_sympnets_out_by_their_maps_and_the_rest_by_rk4(tmp_path):
    """A tiny run (2 epochs, 1 seed, T = 1): every model's arrays, one map application per step for
    the SympNets and four field evaluations for the others, symplectic maps, the stored counts."""
    import dataclasses

    from hnnbook import config as C
    from hnnbook.analyses import baselines as A
    from hnnbook.experiments import baselines

    cfg = C.baselines_pendulum()
    cfg = dataclasses.replace(cfg, data=dataclasses.replace(cfg.data, n_trajectories=20, t_end=1.0),
                              train=dataclasses.replace(cfg.train, epochs=2), seeds=(42,), horizons=(0.5, 1.0))
    res = baselines.run(cfg, root=tmp_path, progress=False)
    assert [str(k) for k in res["kinds"]] == ["mlp", "hnn", "separable_hnn", "g_sympnet", "la_sympnet", "lnn"]
    for k in res["kinds"]:
        assert res[f"drift_{k}"].shape == (1, 3, 2) and res[f"curve_{k}"].shape[0] == 1
        assert float(res[f"evals_{k}"]) == (1 if k in baselines.MAPS else 4)
    assert int(res["n_parameters_g_sympnet"]) == 8_640 and int(res["n_parameters_lnn"]) == 8_577
    assert res["symplectic_g_sympnet"].max() < 1e-12 and "symplectic_lnn" not in res
    rep = A.report(res)
    # 4 energy and 3 trajectory hypotheses (the paper's headline is judged in chapter 03, not repeated here)
    assert len(rep.claims.items) == 7 and all(c.hypothesis for c in rep.claims.items)
    assert all(s.holds for s in rep.claims.sanity[:2])
    assert 0.0 <= float(res["guarded_lnn"].min()) <= float(res["guarded_lnn"].max()) <= 1.0

    kcfg = C.baselines_kepler(lnn=True)
    kcfg = dataclasses.replace(kcfg, data=dataclasses.replace(kcfg.data, n_trajectories=20, t_end=1.0),
                               train=dataclasses.replace(kcfg.train, epochs=2), seeds=(42,), horizons=(0.5, 1.0))
    kres = baselines.KEPLER.run(kcfg, root=tmp_path, progress=False)
    assert [str(k) for k in kres["kinds"]] == ["mlp", "hnn", "separable_hnn", "g_sympnet", "la_sympnet", "lnn"]
    assert int(kres["n_parameters_g_sympnet"]) == 34_680 and kres["symplectic_g_sympnet"].max() < 1e-12
    assert int(kres["n_parameters_lnn"]) == 34_049 and float(kres["lnn_guard"]) == C.LNN_GUARD
    assert "unknown" not in {str(c) for k in kres["kinds"] for c in kres[f"cpu_{k}"]}
    both = A.report(res, kres)
    assert len(both.claims.items) == 7 + 7 and "kepler_drift" in both.tables
    assert both.values["kepler_test_orbits"] == 3 and len(both.claims.sanity) == 6

    dcfg = C.baselines_double_pendulum("chaotic")
    dcfg = dataclasses.replace(dcfg, data=dataclasses.replace(dcfg.data, n_trajectories=20, t_end=1.0),
                               train=dataclasses.replace(dcfg.train, epochs=2), seeds=(42,), horizons=(0.5, 1.0))
    dres = baselines.DOUBLE_PENDULUM["chaotic"].run(dcfg, root=tmp_path, progress=False)
    assert [str(k) for k in dres["kinds"]] == ["mlp", "hnn", "separable_hnn", "g_sympnet", "la_sympnet"]
    assert int(dres["n_parameters_g_sympnet"]) == 8_896 and dres["symplectic_la_sympnet"].max() < 1e-12
    lo, hi = C.DOUBLE_PENDULUM_BANDS["chaotic"]
    assert lo - 1e-9 <= float(dres["h0"].min()) and float(dres["h0"].max()) <= hi + 1e-9
    three = A.report(res, kres, {"chaotic": dres})
    # no paper headline on the double pendulum: the separable HNN and each SympNet's drift, the SympNets' MSE
    assert len(three.claims.items) == 7 + 7 + 5 and "dp_chaotic_drift" in three.tables
    assert len(three.claims.sanity) == 6 + 2 and three.values["dp_chaotic_h0_max"] <= hi + 1e-9


def test_the_lnn_guard_is_checked_only_on_states_before_each_orbit_diverged():
    """A diverged orbit's states are not the model's dynamics (and may be NaN): the guard check
    keeps every GUARD_STRIDE-th state of each orbit up to its divergence step, in rollout order."""
    from types import SimpleNamespace

    import numpy as np

    from hnnbook.experiments import baselines

    k = baselines.GUARD_STRIDE
    traj = np.arange(5 * k * 2 * 2, dtype=float).reshape(5 * k, 2, 2)
    traj[3 * k:, 1] = np.nan                                  # orbit 1 diverged at step 3k
    kept = baselines._before_divergence(SimpleNamespace(traj=traj, first=np.array([5 * k, 3 * k])))
    expected = [traj[s, n] for s in range(0, 5 * k, k) for n in (0, 1) if n == 0 or s < 3 * k]
    assert np.isfinite(kept).all() and np.array_equal(kept, np.array(expected))
