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
