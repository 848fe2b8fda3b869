"""The model's figures (plotting/model.py), and what every figure of the package shares: one
style (plotting/style.STYLE) and one table of axis labels (plotting/style.LABELS).

The checks read the returned Figure's artists.
"""

import math

import numpy as np
import pytest
from matplotlib.text import Text

from susp_cli.commands.predict import build_model
from susp_cli.model.scenarios import predict_addition, predict_flow_curve
from susp_cli.plotting.model import addition_figure, flow_curve_figure
from susp_cli.plotting.results import (FLAGGED_GID, contact_contributions, eta_alpha, flow_curves,
                                       jamming_points)
from susp_cli.plotting.style import LABELS, STYLE

from test_plotting import make_jamming, make_results

P0 = [0.5, 0.57]


@pytest.fixture(scope="module")
def model():
    return build_model("yu-standish", 0.64, 0.58)


@pytest.fixture(scope="module")
def fines(model):
    return predict_addition(model, "fines", 4.0, P0, [0.25, math.inf], n_alpha=41)


@pytest.fixture(scope="module")
def flow(model):
    return predict_flow_curve(model, 4.0, [0.0, 0.25], [0.55, 0.62], [0.0, 0.1, 1.0, 10.0, 100.0, math.inf])


@pytest.fixture(scope="module")
def figures(fines, flow):
    """One of each figure the commands draw: susp plot's four kinds, susp fit --plot's, and
    susp predict's two."""
    ds, jam = make_results(), make_jamming()
    return {"plot flow-curve": flow_curves(ds, delta=4, phi=0.6, per="alpha"),
            "plot eta-alpha": eta_alpha(ds, delta=4, stress=100, per="phi"),
            "plot contacts": contact_contributions(ds, delta=4, phi=0.55, stress=10),
            "jamming (fit --plot, plot)": jamming_points(jam),
            "predict fines": addition_figure(fines),
            "predict flow-curve": flow_curve_figure(flow)}


def data_axes(fig):
    """The axes that show a quantity (not the 'jammed' strips above the viscosity panels)."""
    return [ax for ax in fig.axes if ax.get_ylabel() != "jammed"]


def test_every_axis_label_comes_from_the_one_table(figures):
    allowed = set(LABELS.values())
    for name, fig in figures.items():
        for ax in data_axes(fig):
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                assert label == "" or label in allowed, (name, label)
            assert ax.get_ylabel() in allowed, name  # every panel names its quantity


def test_the_same_quantity_reads_the_same_in_every_command(figures):
    """eta_r, alpha and the stress carry one label whichever command drew them."""
    seen: dict[str, set[str]] = {}
    for name, fig in figures.items():
        for ax in data_axes(fig):
            for label in (ax.get_xlabel(), ax.get_ylabel()):
                key = next((k for k, v in LABELS.items() if v == label), None)
                if key is not None:
                    seen.setdefault(key, set()).add(name)
    assert len(seen["eta_r"]) >= 4 and len(seen["alpha"]) >= 4 and len(seen["stress"]) >= 2
    assert {"predict fines", "plot eta-alpha"} <= seen["alpha"]
    assert {"predict flow-curve", "plot flow-curve"} <= seen["stress"]


def test_every_figure_is_drawn_in_the_house_style(figures):
    for name, fig in figures.items():
        for ax in fig.axes:
            assert ax.xaxis.label.get_fontsize() == STYLE["axes.labelsize"], name
            for loc in ("left", "center"):
                if ax.get_title(loc):
                    (title,) = [t for t in ax.get_children() if isinstance(t, Text) and t.get_text() == ax.get_title(loc)]
                    assert title.get_fontsize() == STYLE["axes.titlesize"], name
            ticks = [t for t in ax.xaxis.get_major_ticks() + ax.yaxis.get_major_ticks() if t.label1.get_text()]
            for t in ticks:
                assert t.label1.get_fontsize() == STYLE["xtick.labelsize"], name
                assert t.tick1line.get_marker() in (2, 0), name  # TICKUP / TICKRIGHT: ticks point in
            legend = ax.get_legend()
            if legend is not None:
                assert legend.get_texts()[0].get_fontsize() == STYLE["legend.fontsize"], name
        for legend in fig.legends:
            assert legend.get_texts()[0].get_fontsize() == STYLE["legend.fontsize"], name


def _lines_by_label(ax):
    return {ln.get_label(): ln for ln in ax.lines if not ln.get_label().startswith("_")}


def test_addition_figure_draws_the_paths_and_their_jammed_ranges(fines):
    fig = addition_figure(fines)
    axes = data_axes(fig)
    strips = [ax for ax in fig.axes if ax.get_ylabel() == "jammed"]
    assert len(axes) == 3 * fines.sizes["stress"] and len(strips) == 2 * fines.sizes["stress"]
    alpha = fines["alpha"].values
    for row, s in enumerate(fines["stress"].values):
        eta_ax = axes[3 * row + 1]  # (b): eta_r against alpha
        lines = _lines_by_label(eta_ax)
        for k, p in enumerate(P0):
            sub = fines.sel(stress=s, phi_init=p)
            (line,) = [ln for lab, ln in lines.items() if f"= {p:.3g}$" in lab]
            x, y = (np.asarray(v, dtype=float) for v in line.get_data())
            np.testing.assert_array_equal(x, alpha)
            jam = sub["jammed"].values.astype(bool)
            np.testing.assert_allclose(y[~jam], sub["eta_r"].values[~jam], rtol=1e-12)
            assert np.isnan(y[jam]).all()
        # one bar per jammed path in the strip above (b), in the path's colour
        bars = [ln for ln in strips[2 * row].lines]
        assert len(bars) == int(fines.sel(stress=s)["jammed"].any("alpha").sum())


def test_flow_curve_figure_draws_the_model_and_its_limits(flow):
    fig = flow_curve_figure(flow)
    (ax,) = data_axes(fig)
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    stress = flow["stress"].values
    finite = np.isfinite(stress) & (stress > 0)
    lines = _lines_by_label(ax)
    for a in flow["alpha"].values:
        for p in flow["phi"].values:
            sub = flow.sel(alpha=a, phi=p)
            label = next(lab for lab in lines if f"= {a:g}$" in lab and f"= {p:g}$" in lab)
            x, y = (np.asarray(v, dtype=float) for v in lines[label].get_data())
            np.testing.assert_array_equal(x, stress[finite])
            jam = sub["jammed"].values.astype(bool)[finite]
            np.testing.assert_allclose(y[~jam], sub["eta_r"].values[finite][~jam], rtol=1e-12)
    # the two limits as horizontal lines at the model's eta_r there (those that flow)
    levels = sorted(float(ln.get_ydata()[0]) for ln in ax.lines
                    if len(ln.get_ydata()) == 2 and ln.get_ydata()[0] == ln.get_ydata()[1]
                    and ln.get_linestyle() in (":", "--"))
    ends = flow["eta_r"].sel(stress=[0.0, math.inf]).values.ravel()
    np.testing.assert_allclose(levels, sorted(ends[np.isfinite(ends)]), rtol=1e-12)


def test_jamming_figure_marks_flagged_fits_and_names_the_branch():
    """`susp fit --plot` draws this figure: open circles where the fit was flagged, the
    stress of each branch in the panel's title."""
    jam = make_jamming()
    notes = np.full(jam["phi_j0"].shape, "ok", dtype=object)
    notes[1, 3] = "fit 0.7 above the smallest jammed phi; clipped to it"
    jam["phi_j0_note"] = (("delta", "alpha"), notes.astype(str))
    jam["phi_jmu_note"] = (("delta", "alpha"), np.full(jam["phi_jmu"].shape, "ok"))
    jam["phi_j0_stress"][:] = 0.0
    jam["phi_jmu_stress"][:] = 100.0
    ax0, ax1 = jamming_points(jam).axes
    (circles,) = [ln for ln in ax0.lines if ln.get_gid() == FLAGGED_GID]
    np.testing.assert_array_equal(circles.get_xdata(), [jam["alpha"].values[3]])
    np.testing.assert_array_equal(circles.get_ydata(), [jam["phi_j0"].values[1, 3]])
    assert not [ln for ln in ax1.lines if ln.get_gid() == FLAGGED_GID]
    assert ax0.get_title("left").endswith(r"$\sigma/\sigma_0 \to 0$")
    assert ax1.get_title("left").endswith("= 100$")
