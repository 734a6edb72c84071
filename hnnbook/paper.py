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

#: §4.4: learned vs true Hamiltonian on the 200 x 200 grid; ``share`` of the range of H (RMSE,
#: L∞) or of the mean ‖∇H‖ (gradient error).
LEARNED_H = {"rmse": (7.3e-5, 0.0001), "linf": (2.0e-4, 0.0002), "grad_err": (3.0e-4, 0.0004)}

#: §4.5, Table 4 (T = 10): per H0 tercile, the H0 range and mean, then (mean, std) of A and B
#: trajectory MSE and of A and B energy drift.
STRATIFIED_HORIZON = 10.0
STRATIFIED = {
    "Low": {"h0_range": (0.041, 0.148), "h0_mean": 0.090, "mse_mlp": (1.24e-6, 1.16e-6), "mse_hnn": (4.56e-6, 2.65e-6),
            "drift_mlp": (4.16e-4, 2.23e-4), "drift_hnn": (1.26e-4, 0.41e-4)},
    "Medium": {"h0_range": (0.169, 0.266), "h0_mean": 0.218, "mse_mlp": (2.08e-6, 1.73e-6),
               "mse_hnn": (1.38e-6, 1.06e-6), "drift_mlp": (7.58e-4, 5.60e-4), "drift_hnn": (2.11e-4, 0.89e-4)},
    "High": {"h0_range": (0.340, 0.846), "h0_mean": 0.567, "mse_mlp": (5.07e-6, 5.38e-6),
             "mse_hnn": (9.29e-7, 7.19e-7), "drift_mlp": (1.78e-3, 1.35e-3), "drift_hnn": (3.12e-4, 1.48e-4)},
}
#: §4.5 text: drift growth low -> high tercile, A and B; the bound it states on the HNN's tercile
#: means; and the advantage A/B in the low and the high tercile.
STRATIFIED_GROWTH = {"mlp": 4.3, "hnn": 2.5}
STRATIFIED_HNN_BOUND = 3.2e-4
STRATIFIED_ADVANTAGE = {"Low": 3.3, "High": 5.7}

#: §4.6, Table 5: test derivative MSE by training budget N_traj: (A (mean, std), B (mean, std), A/B).
SAMPLE_EFFICIENCY = {8: ((3.31e-5, 0.38e-5), (6.59e-5, 1.72e-5), 0.50), 16: ((1.04e-5, 0.09e-5), (3.46e-6, 1.45e-6), 3.0),
                     32: ((2.05e-6, 0.53e-6), (3.89e-7, 1.20e-7), 5.3), 64: ((2.53e-7, 0.73e-7), (9.25e-8, 3.99e-8), 2.7)}

#: §4.7, Table 6: µs per step of the paper's four inference paths (one trajectory).
COMPUTE_US = {"analytic_rk4": 85.0, "mlp_rk4": 801.0, "hnn_autograd_rk4": 2193.0, "hnn_autograd_verlet": 1370.0}

#: §6 "Setup": trainable parameters of the 6 → 128³ → {6, 1} Kepler networks.
KEPLER_PARAMETERS = {"mlp": 34_694, "hnn": 34_049}
