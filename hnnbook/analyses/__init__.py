"""Per-chapter analyses: result arrays in, a :class:`~hnnbook.book.Report` out.

Contract: one module per chapter, named like the chapter (``long_horizon`` for
``03_long_horizon.md``), with ``SLUG`` (the chapter's glue prefix) and ``report(...)``: a pure
function of experiment results (no training, no I/O, nothing from :mod:`hnnbook.data`,
:mod:`hnnbook.models` or the experiments' internals). Each puts the paper's values
(:mod:`hnnbook.paper`) beside ours and turns each claim into an executable check with its
criterion stated. :mod:`~hnnbook.analyses.tables` holds what they share.

Conventions: mean ± sample std (ddof = 1) over seeds of the per-seed mean over the test
trajectories; ratios are ratios of means, as in the paper.
"""

from hnnbook.analyses import (
                              baselines,
                              compute_cost,
                              double_pendulum,
                              energy_stratified,
                              exact_references,
                              fit_quality,
                              henon_heiles,
                              kepler,
                              ladder,
                              learned_hamiltonian,
                              long_horizon,
                              method,
                              remedies,
                              sample_efficiency,
                              statistics,
                              tables,
                              verlet_diagnostic,
)

__all__ = ["baselines", "compute_cost", "double_pendulum", "energy_stratified", "exact_references", "fit_quality", "henon_heiles", "kepler", "ladder",
           "learned_hamiltonian", "long_horizon", "method", "remedies", "sample_efficiency", "statistics", "tables",
           "verlet_diagnostic"]
