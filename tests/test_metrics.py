"""hnnbook.metrics: definitions checked on cases with known answers."""

import warnings

import numpy as np
import torch  # noqa: F401

from hnnbook import metrics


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
    b = metrics.terciles(h0)
    assert sorted(np.concatenate(b).tolist()) == list(range(15)) and [len(x) for x in b] == [5, 5, 5]
    assert h0[b[0]].max() < h0[b[1]].min() and h0[b[1]].max() < h0[b[2]].min()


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


