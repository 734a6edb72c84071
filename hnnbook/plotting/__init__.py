"""Figures: a result in, a ``matplotlib`` Figure out, drawn from the arrays it shows.

Colours, line styles, markers and names are the book's (:mod:`hnnbook.names`); runs are read
through :meth:`hnnbook.experiments.Result.rollout`. Every figure is :data:`WIDTH` inches wide,
the page's text column at 96 px per inch, so its text shows at its point size; labels are
mathtext. :func:`hnnbook.book.setup` draws them at twice the screen's resolution.
"""


from hnnbook.plotting.baselines import baselines_drift
from hnnbook.plotting.chaos import double_pendulum_drift, hh_drift, lyapunov_exponents, poincare_sections
from hnnbook.plotting.common import DRIFT, WIDTH
from hnnbook.plotting.ladder import ladder_ratios
from hnnbook.plotting.paper import (
    data_phase_portrait,
    drift_bar,
    drift_vs_time,
    energy_vs_time,
    grid_curves,
    hamiltonian_contours,
    kepler_conservation,
    kepler_orbit,
    long_horizon_portrait,
    loss_curves,
    mixed_derivative,
    sample_efficiency,
    short_horizon,
    stratified_drift,
)

__all__ = ["DRIFT", "WIDTH", "baselines_drift", "data_phase_portrait", "double_pendulum_drift", "drift_bar", "drift_vs_time",
           "energy_vs_time", "grid_curves", "hamiltonian_contours", "hh_drift", "kepler_conservation", "kepler_orbit", "ladder_ratios",
           "long_horizon_portrait", "loss_curves", "lyapunov_exponents", "mixed_derivative", "poincare_sections",
           "sample_efficiency", "short_horizon", "stratified_drift"]
