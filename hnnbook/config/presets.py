"""The book's experiments as configs, under the active profile.

The profile (``full`` = the paper's protocol, the default; ``quick`` for tests) is read in
exactly one place, :func:`profile`, and applied in exactly one, :func:`apply_profile`: it shrinks
sizes (trajectories, epochs, seeds, horizons, budgets), never methods.
"""

from __future__ import annotations

import dataclasses
import os

from hnnbook.config.data import DataConfig
from hnnbook.config.protocol import (
    SEPARABLE,
    BandsConfig,
    ChaosConfig,
    DrawsConfig,
    ExperimentConfig,
    GridConfig,
    ModelConfig,
    RoundoffConfig,
    SweepConfig,
)

PROFILES = ("full", "quick")


def profile() -> str:
    """The active profile, from ``HNNBOOK_PROFILE`` (default ``full``: the paper's protocol)."""
    name = os.environ.get("HNNBOOK_PROFILE", "full")
    if name not in PROFILES:
        raise ValueError(f"HNNBOOK_PROFILE={name!r} is invalid: allowed one of {PROFILES}")
    return name


#: What the quick profile keeps: 20 trajectories of T = 2, 3 epochs, 2 seeds, horizons up to
#: ``QUICK["max_horizon"]`` (or the first), training budgets 4 and 8, 2 data draws with 50 fresh
#: initial conditions.
QUICK = {"n_trajectories": 20, "t_end": 2.0, "epochs": 3, "seeds": 2, "max_horizon": 10.0, "budgets": (4, 8),
         "draws": 2, "fresh": 50}


def apply_profile(cfg, *, max_horizon: float | None = None):
    """``cfg`` under the active profile: unchanged for ``full``; for ``quick``, every experiment
    in it shrunk by :data:`QUICK` (``max_horizon`` overrides its horizon cap)."""
    if profile() == "full":
        return cfg
    if isinstance(cfg, SweepConfig):
        return SweepConfig(experiment=apply_profile(cfg.experiment, max_horizon=max_horizon), budgets=QUICK["budgets"])
    if isinstance(cfg, DrawsConfig):
        return DrawsConfig(experiment=apply_profile(cfg.experiment, max_horizon=max_horizon),
                           data_seeds=cfg.data_seeds[:QUICK["draws"]], fresh=QUICK["fresh"], fresh_seed=cfg.fresh_seed)
    if isinstance(cfg, RoundoffConfig):
        return RoundoffConfig(experiment=apply_profile(cfg.experiment, max_horizon=max_horizon), engines=cfg.engines,
                              fresh=QUICK["fresh"], fresh_seed=cfg.fresh_seed)
    if isinstance(cfg, GridConfig):
        return GridConfig(main=apply_profile(cfg.main, max_horizon=max_horizon),
                          separable=apply_profile(cfg.separable, max_horizon=max_horizon))
    cap = QUICK["max_horizon"] if max_horizon is None else max_horizon
    return dataclasses.replace(
        cfg,
        data=dataclasses.replace(cfg.data, n_trajectories=QUICK["n_trajectories"], t_end=QUICK["t_end"]),
        train=dataclasses.replace(cfg.train, epochs=QUICK["epochs"]),
        seeds=cfg.seeds[:QUICK["seeds"]],
        horizons=tuple(h for h in cfg.horizons if h <= cap) or cfg.horizons[:1],
    )


def pendulum() -> ExperimentConfig:
    """The paper's main pendulum experiment (§3, §4.1-§4.5, §5): 5 seeds x {MLP, HNN}."""
    return apply_profile(ExperimentConfig())


#: The Kepler experiment's horizon cap under the quick profile.
KEPLER_QUICK_HORIZON = 2.0


def _kepler() -> ExperimentConfig:
    return ExperimentConfig(
        name="kepler", data=DataConfig(system="kepler", n_trajectories=60, t_end=6.0),
        models=(ModelConfig(kind="mlp", hidden=(128, 128, 128)), ModelConfig(kind="hnn", hidden=(128, 128, 128))),
        horizons=(1.0, 2.0, 5.0, 10.0))


def kepler() -> ExperimentConfig:
    """The paper's §6 Kepler experiment: 60 near-circular orbits of T = 6, 6→128³→{6, 1} networks
    (quick profile: horizons up to T = 2)."""
    return apply_profile(_kepler(), max_horizon=KEPLER_QUICK_HORIZON)


#: The baselines the paper names (limitation (ii)), on the pendulum. G-SympNet: 8 gradient modules
#: of width 360, 8,640 parameters (the MLP's 8,642: the closest count 8 modules allow). LA-SympNet:
#: 16 layers of 4 linear sublayers and an activation module, 118 parameters: at d = 1 a layer holds
#: 7, so the MLP's count would take about 1,235 layers (our choice, stated in chapter 15). LNN: the
#: HNN's 2→64³→1 network, 8,577 parameters.
PENDULUM_BASELINES = (ModelConfig(kind="g_sympnet", module_widths=(360,) * 8), ModelConfig(kind="la_sympnet", sublayer_counts=(4,) * 16),
                      ModelConfig(kind="lnn"))


def baselines_pendulum() -> ExperimentConfig:
    """MLP, HNN, separable HNN and the baselines of :data:`PENDULUM_BASELINES` on the pendulum
    protocol, 5 seeds (the first three are the committed models of chapters 03 and 08)."""
    return apply_profile(ExperimentConfig(name="baselines_pendulum",
                                          models=(ModelConfig(kind="mlp"), ModelConfig(kind="hnn"), SEPARABLE,
                                                  *PENDULUM_BASELINES)))


#: The same baselines on Kepler (d = 3), matched to the Kepler MLP's 34,694 and HNN's 34,049: the
#: G-SympNet's 8 modules of width 867 (34,680), the LA-SympNet's 16 layers (762), the LNN's
#: 6→128³→1 (34,049), and a separable HNN of two 3→90³→1 networks (33,662).
KEPLER_BASELINES = (ModelConfig(kind="g_sympnet", module_widths=(867,) * 8), ModelConfig(kind="la_sympnet", sublayer_counts=(4,) * 16),
                    ModelConfig(kind="lnn", hidden=(128, 128, 128)))


def baselines_kepler(*, lnn: bool = True) -> ExperimentConfig:
    """The Kepler experiment's models, a separable HNN and :data:`KEPLER_BASELINES`.

    Under this protocol the Kepler LNN does not train into an Euler–Lagrange model (its
    singular-Hessian guard acts along its rollouts; ``tools/lnn_guard.py --system kepler`` and
    chapter 15), and at ~33 min per model on one core it is the book's costliest training:
    ``lnn=False`` leaves it out."""
    k = kepler()
    chosen = KEPLER_BASELINES if lnn else tuple(m for m in KEPLER_BASELINES if m.kind != "lnn")
    return dataclasses.replace(k, name="baselines_kepler",
                               models=(*k.models, ModelConfig(kind="separable_hnn", hidden=(90, 90, 90)), *chosen))


def separable() -> ExperimentConfig:
    """The separable HNN on the pendulum protocol (future work (a)): 5 seeds, 45-wide twin networks
    (8,552 parameters, 0.3 % below the generic HNN's 8,577)."""
    return apply_profile(ExperimentConfig(name="separable", models=(SEPARABLE,)))


def henon_heiles() -> ExperimentConfig:
    """Hénon-Heiles under the pendulum protocol (future work (c)): MLP vs HNN vs separable HNN.

    MLP 4→64³→4 (8,900 parameters), HNN 4→64³→1 (8,705), separable HNN 2 x (2→45³→1) (8,642,
    0.7 % below the HNN: the 45-wide pair matched on the pendulum, kept for both systems).
    """
    return apply_profile(ExperimentConfig(
        name="henon_heiles", data=DataConfig(system="henon_heiles"),
        models=(ModelConfig(kind="mlp"), ModelConfig(kind="hnn"), SEPARABLE)))


#: The rungs between the MLP and the HNN (issue 31), parameter-matched to each system's MLP within
#: 1 % (counts in chapter 16): the second-order net's acceleration 2d→w³→d and the Newtonian net's
#: force d→w³→d, at the widths that come closest with (near-)equal layers.
LADDER_WIDTHS = {"pendulum": {"second_order": (64, 64, 64), "newtonian": (64, 64, 65)},
                 "henon_heiles": {"second_order": (64, 64, 65), "newtonian": (65, 65, 65)},
                 "kepler": {"second_order": (129, 129, 129), "newtonian": (129, 129, 129)}}


def ladder(system: str) -> ExperimentConfig:
    """MLP → second-order net → Newtonian net → separable HNN → HNN on ``system`` (one of
    :data:`LADDER_WIDTHS`: those whose momentum is the velocity), under that system's protocol: the
    MLP, separable HNN and HNN are the committed models of its own experiment."""
    if system not in LADDER_WIDTHS:
        raise ValueError(f"system={system!r} is invalid: allowed one of {tuple(LADDER_WIDTHS)} (the ladder needs "
                         "q̇ = p: unit masses, T = |p|²/2)")
    base = {"pendulum": baselines_pendulum, "henon_heiles": henon_heiles, "kepler": baselines_kepler}[system]()
    by = {m.kind: m for m in base.models}
    rungs = tuple(ModelConfig(kind=k, hidden=w) for k, w in LADDER_WIDTHS[system].items())
    return dataclasses.replace(base, name=f"ladder_{system}",
                               models=(by["mlp"], *rungs, by["separable_hnn"], by["hnn"]))


def integrator_grid() -> GridConfig:
    """The model x integrator grid: the main experiment's models and the separable HNN's."""
    return apply_profile(GridConfig(main=ExperimentConfig(),
                                    separable=ExperimentConfig(name="separable", models=(SEPARABLE,))))


def sample_efficiency() -> SweepConfig:
    """The paper's sample-efficiency sweep: N_traj in {8, 16, 32, 64}, 5 seeds, both models."""
    return apply_profile(SweepConfig())


def data_draws() -> DrawsConfig:
    """The main pendulum experiment on 5 draws of the data (seeds 0-4), scored on its 15 test orbits
    and on 1,000 fresh initial conditions within each draw's training energy range."""
    return apply_profile(DrawsConfig())


def kepler_draws() -> DrawsConfig:
    """The Kepler experiment on 5 draws of the data (seeds 0-4; the first is the committed one),
    scored on its test orbits and on 1,000 fresh initial conditions within each draw's training
    energy range."""
    return apply_profile(DrawsConfig(experiment=_kepler()), max_horizon=KEPLER_QUICK_HORIZON)


def roundoff() -> RoundoffConfig:
    """The main pendulum experiment trained by the NumPy engine (the book's) and the torch engine."""
    return apply_profile(RoundoffConfig())


#: The double pendulum's two energy bands, chosen by measurement (chapter 14 shows it): below
#: about −2 every orbit we sampled is regular, between −1 and −0.5 nearly every one is chaotic
#: (and the lower arm cannot turn over below −1, the energy of the lower arm upright).
DOUBLE_PENDULUM_BANDS = {"regular": (-2.5, -2.0), "chaotic": (-1.0, -0.5)}


def double_pendulum(band: str) -> ExperimentConfig:
    """The pendulum protocol on the double pendulum in one energy band (future work (c)-(d)): MLP
    4→64³→4 (8,900 parameters), HNN 4→64³→1 (8,705), separable HNN 2 x (2→45³→1) (8,642), 5 seeds."""
    if band not in DOUBLE_PENDULUM_BANDS:
        raise ValueError(f"band={band!r} is invalid: allowed one of {tuple(DOUBLE_PENDULUM_BANDS)}")
    e_min, e_max = DOUBLE_PENDULUM_BANDS[band]
    return apply_profile(ExperimentConfig(
        name=f"double_pendulum_{band}", data=DataConfig(system="double_pendulum", ic={"e_min": e_min, "e_max": e_max}),
        models=(ModelConfig(kind="mlp"), ModelConfig(kind="hnn"), SEPARABLE)))


#: The SympNets on the double pendulum (d = 2), matched to its MLP's 8,900: the G-SympNet's 8
#: modules of width 278 (8 x 278 x (d + 2) = 8,896), the LA-SympNet's 16 layers of 4 sublayers (our
#: choice, as on the other systems; not matched). No LNN: the double pendulum's momenta are not its
#: velocities, so an LNN would need the Legendre map first (:mod:`hnnbook.models.lnn`).
DOUBLE_PENDULUM_BASELINES = (ModelConfig(kind="g_sympnet", module_widths=(278,) * 8),
                             ModelConfig(kind="la_sympnet", sublayer_counts=(4,) * 16))


def baselines_double_pendulum(band: str) -> ExperimentConfig:
    """The double pendulum's models in one band (those of :func:`double_pendulum`, the committed
    models of chapter 14) and the SympNets of :data:`DOUBLE_PENDULUM_BASELINES`."""
    dp = double_pendulum(band)
    return dataclasses.replace(dp, name=f"baselines_double_pendulum_{band}",
                               models=(*dp.models, *DOUBLE_PENDULUM_BASELINES))


def double_pendulum_bands() -> BandsConfig:
    """The double pendulum in both bands of :data:`DOUBLE_PENDULUM_BANDS` (chapter 14)."""
    return BandsConfig(bands=tuple(double_pendulum(b) for b in DOUBLE_PENDULUM_BANDS),
                       labels=tuple(DOUBLE_PENDULUM_BANDS))


#: A Hénon-Heiles band where most orbits are chaotic: up to just below the escape energy 1/6.
HENON_HEILES_CHAOTIC = (0.15, 0.1666)


def chaos() -> ChaosConfig:
    """Lyapunov exponents of the test orbits of both double-pendulum bands, the Hénon-Heiles band of
    chapter 12 and a Hénon-Heiles band near the escape energy (quick profile: T = 20)."""
    hh = henon_heiles().data
    bands = (*(c.data for c in double_pendulum_bands().bands), hh,
             dataclasses.replace(hh, ic={"e_min": HENON_HEILES_CHAOTIC[0], "e_max": HENON_HEILES_CHAOTIC[1]}))
    labels = ("double_pendulum_regular", "double_pendulum_chaotic", "henon_heiles", "henon_heiles_near_escape")
    return ChaosConfig(bands=bands, labels=labels, t_max=500.0 if profile() == "full" else 20.0)
