"""Figures: drawn from the stored results, at the page's width, with the book's names, styles and
the defects of issue 16 gone (minor tick labels on a custom log axis, an off-centre difference
scale, raw keys in legends, bars on log axes)."""

import matplotlib

matplotlib.use("Agg")

import pytest  # noqa: E402

from hnnbook import config as C  # noqa: E402
from hnnbook import experiments as E  # noqa: E402
from hnnbook import names, plotting  # noqa: E402


@pytest.fixture(scope="module")
def pendulum():
    return E.pendulum.run(C.pendulum())


def _texts(fig):
    return [t.get_text() for ax in fig.axes for t in (*ax.get_xticklabels(), *ax.get_yticklabels(), ax.title,
                                                       ax.xaxis.label, ax.yaxis.label)]


def test_every_figure_is_the_pages_width_or_narrower(pendulum):
    for fn in (plotting.drift_bar, plotting.drift_vs_time, plotting.long_horizon_portrait, plotting.loss_curves,
               plotting.hamiltonian_contours, plotting.stratified_drift):
        w, _ = fn(pendulum).get_size_inches()
        assert w <= plotting.WIDTH + 1e-9, fn.__name__


def test_the_sample_efficiency_axis_shows_the_budgets_only():
    """Chapter 06 printed "3 × 10¹32": matplotlib's minor labels on top of the custom ticks."""
    fig = plotting.sample_efficiency(E.sample_efficiency.run(C.sample_efficiency()))
    ax = fig.axes[0]
    fig.canvas.draw()
    assert [t.get_text() for t in ax.get_xticklabels()] == ["8", "16", "32", "64"]
    assert all(t.get_text() == "" for t in ax.get_xticklabels(minor=True))


def test_the_difference_scale_is_centred_on_zero(pendulum):
    fig = plotting.hamiltonian_contours(pendulum)
    mesh = next(c for ax in fig.axes for c in ax.collections if c.norm is not None and hasattr(c.norm, "vcenter"))
    assert mesh.norm.vcenter == 0.0 and mesh.norm.vmin == -mesh.norm.vmax


def test_points_not_bars_on_a_log_axis(pendulum):
    for fn in (plotting.drift_bar, plotting.stratified_drift):
        ax = fn(pendulum).axes[0]
        assert ax.get_yscale() == "log" and not ax.patches, fn.__name__  # no bar rectangles


def test_legends_use_the_books_names_and_titles_the_seed_the_tables_use(pendulum):
    hh = E.henon_heiles.run(C.henon_heiles())
    fig = plotting.hh_drift(hh)
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    assert labels == [names.run_with_method(k) for k in ("mlp", "hnn", "separable_hnn", "separable_hnn_verlet")]
    assert all("_" not in x for x in labels)
    assert "seed 42" in fig.axes[0].get_title() and "seed 0" not in fig.axes[0].get_title()
    assert not any("_{" in t and "$" not in t for t in _texts(plotting.drift_vs_time(pendulum)))  # no raw TeX


def test_each_run_has_its_own_colour_label_marker_and_line_style():
    """One style record per run: no two runs share a colour, a label or a marker, and none but the
    truth shares a line style; every model kind has a style under its own name."""
    from hnnbook import config as C

    runs = list(names.STYLE)
    for field in ("color", "label", "marker"):
        assert len({getattr(names.STYLE[r], field) for r in runs}) == len(runs), field
    assert len({str(names.STYLE[r].ls) for r in runs if r != "rk4_truth"}) == len(runs) - 1
    assert set(C.MODEL_KINDS) <= set(names.STYLE) and set(C.MODEL_KINDS) <= set(names.MODEL)
