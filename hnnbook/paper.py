"""The paper's reported values, transcribed from ``matched_integrator_hnn.tex``.

These are the only typed-in numbers in the book: they are what we compare against, never
inputs to any computation. Each constant names the table or paragraph it comes from.
Values are ``(mean, std)`` over 5 seeds unless noted.
"""

HORIZONS = (2.0, 5.0, 10.0, 20.0, 50.0, 100.0)

#: §3.2, Table 1: trainable parameters.
PARAMETERS = {"mlp": 8_642, "hnn": 8_577}

#: §3.1: pairs per split.
PAIRS = {"train": 69_930, "val": 14_985, "test": 14_985}

#: §4.1: best-validation and test derivative MSE.
FIT = {
    "val": {"mlp": (1.35e-7, 0.43e-7), "hnn": (7.69e-8, 2.06e-8)},
    "test": {"mlp": (1.97e-7, 0.43e-7), "hnn": (1.09e-7, 0.35e-7)},
    "test_ratio": 1.8,
}

#: Table 2: trajectory MSE per horizon, and the ratio of means.
TRAJ_MSE = {
    "mlp": [(3.12e-7, 1.36e-7), (8.64e-7, 5.34e-7), (2.80e-6, 2.52e-6), (1.41e-5, 1.67e-5), (2.51e-4, 3.61e-4),
            (3.49e-3, 5.23e-3)],
    "hnn": [(1.42e-7, 0.97e-7), (6.71e-7, 4.11e-7), (2.29e-6, 1.34e-6), (8.93e-6, 5.18e-6), (5.53e-5, 3.18e-5),
            (2.21e-4, 1.27e-4)],
    "ratio": [2.2, 1.3, 1.2, 1.6, 4.5, 15.8],
}

#: Table 3: maximum energy drift per horizon. RK4 truth is deterministic; HNN + Verlet is seed 42 only.
DRIFT = {
    "rk4_truth": [1.96e-11, 2.20e-11, 2.20e-11, 2.24e-11, 2.82e-11, 5.00e-11],
    "mlp": [(2.75e-4, 1.20e-4), (5.61e-4, 3.00e-4), (9.85e-4, 6.94e-4), (1.88e-3, 1.47e-3), (4.55e-3, 3.75e-3),
            (9.08e-3, 7.69e-3)],
    "hnn": [(1.51e-4, 0.57e-4), (2.13e-4, 0.92e-4), (2.16e-4, 0.90e-4), (2.16e-4, 0.90e-4), (2.16e-4, 0.90e-4),
            (2.16e-4, 0.90e-4)],
    "hnn_verlet_seed42": [1.66e-4, 2.72e-4, 2.76e-4, 2.83e-4, 4.77e-4, 7.71e-4],
    "ratio_100": 42.0,
    "cv_100": {"mlp": 0.85, "hnn": 0.42},
}

#: §5: HNN + RK4 drift of seed 42 at T = 100 (the Verlet comparison).
HNN_RK4_SEED42_DRIFT_100 = 2.89e-4

#: §6, Table 7: Kepler at T = 1, 2, 5, 10; ((A mean, std), (B mean, std), (ratio mean, ratio std)).
KEPLER_HORIZONS = (1.0, 2.0, 5.0, 10.0)
KEPLER = {
    "mse": [((1.25e-2, 0.28e-2), (4.90e-4, 1.0e-4), (27.0, 10.8)), ((1.17e-1, 0.15e-1), (4.76e-2, 0.61e-2), (2.5, 0.5)),
            ((1.10, 0.10), (1.69e-1, 0.41e-1), (6.8, 1.8)), ((3.27, 0.20), (6.09e-1, 0.86e-1), (5.5, 0.8))],
    "drift": [((3.87e-2, 0.89e-2), (8.98e-3, 1.2e-3), (4.3, 0.8)), ((9.50e-2, 1.5e-2), (2.11e-2, 0.66e-2), (4.7, 1.3)),
              ((2.04e-1, 0.37e-1), (3.50e-2, 1.2e-2), (6.3, 2.3)), ((3.26e-1, 0.80e-1), (4.20e-2, 1.4e-2), (8.0, 1.0))],
    "dL": [((7.56e-2, 0.95e-2), (2.01e-2, 0.29e-2), (3.9, 0.9)), ((1.42e-1, 0.18e-1), (4.28e-2, 0.85e-2), (3.5, 1.1)),
           ((2.79e-1, 0.26e-1), (1.03e-1, 0.29e-1), (2.9, 1.0)), ((7.63e-1, 1.8e-1), (1.82e-1, 0.41e-1), (4.2, 0.5))],
}
#: §6: RK4 on the analytic field at T = 10.
KEPLER_RK4 = {"drift": 7e-12, "dL": 1e-12}
