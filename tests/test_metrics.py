"""hnnbook.metrics and the analysis helpers: definitions checked on cases with known answers."""

import warnings

import numpy as np
import torch

from hnnbook import metrics, systems
from hnnbook.analysis import bootstrap_ratio, terciles
from hnnbook.experiments import _hamiltonian_grid


def test_max_energy_drift_is_running_max():
    """max_{t<=T} |H(t) - H(0)| is non-decreasing in T and picks the right samples."""
    e = np.array([[1.0], [1.2], [0.7], [1.1]])
    np.testing.assert_allclose(metrics.max_energy_drift(e, np.array([1, 2, 3])), [[0.2, 0.3, 0.3]])


def test_running_drift_and_nanmean_skip_what_diverged():
    """The running drift is the running max of |H - H0|, NaN from where H stops being finite; the
    NaN-aware mean skips those entries, is NaN only where all are, and warns about nothing."""
    e = np.array([[1.0, 2.0], [1.5, 2.0], [0.2, np.inf], [1.1, np.nan]])
    run = metrics.running_drift(e)
    np.testing.assert_array_equal(run[:, 0], [0.0, 0.5, 0.8, 0.8])
    assert run[1, 1] == 0.0 and np.isnan(run[2:, 1]).all()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        np.testing.assert_array_equal(metrics.nanmean(run, 1), [0.0, 0.25, 0.8, 0.8])
        assert np.isnan(metrics.nanmean(np.full((2, 3), np.nan), 1)).all()


def test_trajectory_mse_includes_t0_to_t():
    """Trajectory MSE at T averages the squared error over the n + 1 samples t_0..t_n."""
    ref = np.zeros((4, 1, 2))
    pred = np.zeros((4, 1, 2))
    pred[1:, 0, 0] = 1.0
    np.testing.assert_allclose(metrics.trajectory_mse(pred, ref, np.array([1, 3])), [[0.5, 0.75]])


def test_terciles_partition_the_test_set():
    """The three energy buckets partition the indices, in increasing H0."""
    h0 = np.random.default_rng(0).uniform(0, 1, 15)
    b = terciles(h0)
    assert sorted(np.concatenate(b).tolist()) == list(range(15)) and [len(x) for x in b] == [5, 5, 5]
    assert h0[b[0]].max() < h0[b[1]].min() and h0[b[1]].max() < h0[b[2]].min()


class _TruePendulumAsModel:
    """The true H in the learned-Hamiltonian interface, for the grid metrics."""

    def hamiltonian(self, x):
        return systems.Pendulum().hamiltonian(x)

    def grad_hamiltonian(self, x):
        return torch.cat([torch.sin(x[:, :1]), x[:, 1:]], 1)


def test_grid_errors_of_true_h_against_itself_are_zero():
    """Ĥ = H gives zero RMSE, L∞ and gradient error, and a zero mixed derivative."""
    out = _hamiltonian_grid(systems.Pendulum(), [_TruePendulumAsModel()], 1.0)
    for k in ("h_rmse", "h_linf", "grad_err_mean", "mixed_abs_mean"):
        assert out[k][0] < 1e-14, k
    assert abs(out["hpp_abs_mean"][0] - 1.0) < 1e-12


def test_divergence_is_detected_and_masked():
    """A non-finite or escaping rollout is flagged from its first bad step and masked from then on."""
    s = np.zeros((5, 3, 2))
    s[3:, 1] = np.nan
    s[2:, 2, 0] = 1e6
    first = metrics.divergence_index(s)
    np.testing.assert_array_equal(first, [5, 3, 2])
    m = metrics.mask_diverged(np.ones((3, 2)), first, np.array([1, 4]))
    assert np.isnan(m[1:, 1]).all() and not np.isnan(m[0]).any() and not np.isnan(m[1:, 0]).any()


def test_valid_time_and_poincare_section():
    """Valid time is the first threshold crossing; the section finds upward x = 0 crossings."""
    ref = np.zeros((11, 1, 4))
    pred = ref.copy()
    pred[6:, 0, 0] = 1.0
    assert metrics.valid_time(pred, ref, 0.5, 0.1)[0] == 0.6000000000000001 or \
        abs(metrics.valid_time(pred, ref, 0.5, 0.1)[0] - 0.6) < 1e-12
    t = np.linspace(0, 4 * np.pi, 2001)
    traj = np.stack([np.sin(t), np.zeros_like(t), np.cos(t), np.zeros_like(t)], 1)
    assert len(metrics.poincare_section(traj)) == 1  # one upward crossing with px > 0 after t = 0


def test_bootstrap_ratio_brackets_the_mean():
    """The bootstrap interval contains the mean per-seed ratio and is a point for equal ratios."""
    m, lo, hi = bootstrap_ratio(np.array([2.0, 4.0, 6.0]), np.array([1.0, 1.0, 1.0]))
    assert lo <= m <= hi and m == 4.0
    m, lo, hi = bootstrap_ratio(np.array([3.0, 6.0]), np.array([1.0, 2.0]))
    assert m == lo == hi == 3.0


class _BlowUp:
    """A learned field gone wrong: ẋ = 5x leaves |x| < 10³ at t ≈ ln(10³/|x0|)/5, between T = 0.5 and 2."""

    separable = False

    @staticmethod
    def vector_field(x):
        return 5.0 * x


def test_a_diverging_pendulum_rollout_is_reported_and_excluded():
    """The pendulum evaluation (HeldOut.score) reports a divergence with its time, masks the
    metrics from then on, and the tables count it instead of showing a silent NaN."""
    from hnnbook import analysis, config, experiments

    held = experiments.HeldOut.of(config.ExperimentConfig(horizons=(0.5, 2.0)))
    r = held.score(_BlowUp())
    n = len(held.x0)
    assert np.isfinite(r.diverged).all() and ((r.diverged > 0.5) & (r.diverged < 2.0)).all()
    assert np.isfinite(r.drift[:, 0]).all() and np.isnan(r.drift[:, 1]).all() and np.isnan(r.mse[:, 1]).all()
    ok = held.score(systems.Pendulum())  # the truth never diverges
    assert np.isinf(ok.diverged).all() and np.isfinite(ok.drift).all()
    table = analysis.divergence_table({"diverged_x": r.diverged[None], "diverged_y": ok.diverged[None]},
                                      {"x": "blow-up", "y": "truth"}, "test")
    assert table.rows[0][2] == str(n) and table.rows[1][2] == "0" and table.rows[1][3] == "—"
    # a seed's mean skips its diverged trajectories; only an all-diverged seed is NaN
    m = np.stack([ok.drift, np.where(np.arange(n)[:, None] < 3, np.nan, ok.drift)])
    per = analysis._per_seed({"m": m}, "m")
    assert np.allclose(per[1], ok.drift[3:].mean(0)) and np.isnan(analysis._per_seed({"m": r.drift[None]}, "m")[0, 1])
