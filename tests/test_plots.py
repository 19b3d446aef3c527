"""Tests of codesign.plots: every figure draws what it claims and saves to PNG (Agg)."""

from __future__ import annotations

import re
from dataclasses import replace

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import Collection, LineCollection, QuadMesh
from matplotlib.contour import ContourSet
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Circle, Patch, Polygon, Rectangle, Wedge
from matplotlib.quiver import Quiver
from matplotlib.text import Text
from matplotlib.transforms import Bbox
from problems import RUBBER, random_grasp

import gripper_topologies
from codesign.errors import ArgumentError
from codesign.maps import AffineGains, gain_section, stable_regions, sweep
from codesign.model import GraspModel
from codesign.objects import Ellipse
from codesign.plots import (
    plot_coverage,
    plot_gain_section,
    plot_grasp,
    plot_regions,
    plot_sweep,
)

J = np.array([[0.0, -1.0], [1.0, 0.0]])


@pytest.fixture(autouse=True)
def _close_figures():
    """Close every pyplot figure a test opened (plain Figures are garbage collected)."""
    yield
    plt.close("all")


def _toy(c=50.0, gains=(0.0, -50.0, 0.0, 0.0)):
    eye, zero = np.eye(2), np.zeros((2, 2))
    return AffineGains(
        D=eye, Kp0=60 * eye + c * J, Kd0=5 * eye, Kp_basis=[eye, J, zero, zero],
        Kd_basis=[zero, zero, eye, J], gain_names=("kps", "kpas", "kds", "kdas"), gains=gains,
        gain_units=("N*m/rad", "N*m/rad", "N*m*s/rad", "N*m*s/rad"),
    )  # fmt: skip


def _contour_levels(ax):
    return [list(c.levels) for c in ax.get_children() if isinstance(c, ContourSet) and not c.filled]


def _drawn(fig):
    """Draw ``fig`` on an Agg canvas and return the renderer (for window extents)."""
    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    return canvas.get_renderer()


def _saves(fig, tmp_path, name):
    path = tmp_path / f"{name}.png"
    fig.savefig(path, dpi=60)
    assert path.stat().st_size > 1000


def test_gain_section_plot_fills_outlines_and_marks_the_design(tmp_path):
    gmap = gain_section(_toy(), None, ranges=((-120.0, 20.0), (-25.0, 25.0)), resolution=41)
    fig = plot_gain_section(gmap)
    assert isinstance(fig, Figure)
    (ax,) = fig.axes
    assert [0.0] in _contour_levels(ax)  # σ = 0 (and m = 0) outlines
    (design,) = [ln for ln in ax.get_lines() if ln.get_label() == "design"]
    np.testing.assert_allclose(design.get_xydata(), [[-50.0, 0.0]])
    assert ax.get_xlabel() == "kpas [N·m/rad]" and ax.get_ylabel() == "kdas [N·m·s/rad]"
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert {"criterion certifies (m > 0)", "exactly stable (σ > 0)", "design"} <= set(labels)
    assert "exact edge (σ = 0)" in labels
    assert "kps = 0 N·m/rad" in ax.get_title()
    _saves(fig, tmp_path, "section")
    fig = plot_gain_section(gmap, margin_colorbar=True)
    assert len(fig.axes) == 2 and "margin" in fig.axes[1].get_xlabel()  # the bar, below
    _saves(fig, tmp_path, "section_colorbar")


def test_gain_section_plot_draws_on_a_given_axes_and_rejects_other_input():
    fig, ax = plt.subplots()
    gmap = gain_section(_toy(), None, resolution=9, robust_resolution=5)
    assert plot_gain_section(gmap, ax=ax) is fig
    with pytest.raises(ValueError, match="2-D GainMap"):
        plot_gain_section(sweep(_toy(), None, "kpas"))


def _bars(ax):
    return [ln for ln in ax.get_lines() if ln.get_label() == "design's distance to certified edge"]


def test_gain_section_plot_draws_bars_only_to_edges_found_inside_the_frame(tmp_path):
    # kpas = −c cancels the skew part: along kdas the region never ends (distances inf);
    # along kpas its edges are −50 ± 5√60 (closed form)
    edges = -50.0 + np.array([-1.0, 1.0]) * 5 * np.sqrt(60.0)
    gmap = gain_section(_toy(), None, ranges=((-120.0, 20.0), (-25.0, 25.0)), resolution=41)
    assert gmap.robustness[1].certified.down == gmap.robustness[1].certified.up == np.inf
    fig = plot_gain_section(gmap)
    (ax,) = fig.axes
    bars = _bars(ax)
    assert len(bars) == 2  # none along kdas: an infinite distance draws nothing
    for bar in bars:
        xy = bar.get_xydata()
        assert np.all(np.isfinite(xy)) and np.all(xy[:, 1] == 0.0) and xy[0, 0] == -50.0
    np.testing.assert_allclose(sorted(b.get_xdata()[1] for b in bars), edges, rtol=1e-4)
    _saves(fig, tmp_path, "section_bars")
    cut = gain_section(_toy(), None, ranges=((-70.0, 20.0), (-25.0, 25.0)), resolution=41)
    (bar,) = _bars(plot_gain_section(cut).axes[0])  # the lower edge is outside the frame
    np.testing.assert_allclose(bar.get_xdata()[1], edges[1], rtol=1e-4)
    # the default, framed section: every drawn line and contour has finite coordinates
    for axes in (("kpas", "kdas"), ("kps", "kds")):
        ax = plot_gain_section(gain_section(_toy(), None, axes, resolution=41)).axes[0]
        x, y = ax.get_xlim(), ax.get_ylim()
        for line in ax.get_lines():
            xy = line.get_xydata()
            assert np.all(np.isfinite(xy)), (axes, line.get_label())
            if line.get_label() != "design":
                assert np.all((x[0] <= xy[:, 0]) & (xy[:, 0] <= x[1]))
                assert np.all((y[0] <= xy[:, 1]) & (xy[:, 1] <= y[1]))
        for cs in ax.collections:
            for path in getattr(cs, "get_paths", list)():
                assert np.all(np.isfinite(path.vertices))


def test_grasp_plot_draws_every_pad_joint_force_cone_and_approach(tmp_path):
    model = GraspModel(gripper_topologies.load("whole_arm_2r"), RUBBER)
    point = random_grasp(model, np.random.default_rng(2))
    fig = plot_grasp(model, point, shape=Ellipse(a=0.12, b=0.08))
    (ax,) = fig.axes
    circles = [p for p in ax.patches if isinstance(p, Circle)]
    pads = [c for c in circles if c.get_label() == "_pad"]
    assert len(pads) == model.k and len(circles) == model.k + model.n_g
    np.testing.assert_allclose(sorted(c.radius for c in pads), [0.03, 0.03])
    assert len([p for p in ax.patches if isinstance(p, Wedge)]) == model.k  # friction cones
    assert len([p for p in ax.patches if isinstance(p, Polygon)]) == 1  # the object
    (quiver,) = [c for c in ax.get_children() if isinstance(c, Quiver)]
    np.testing.assert_allclose(quiver.U, model.contacts(point, point.q).forces[:, 0])
    assert len(ax.texts) == model.k  # dashed approach arrows (annotations)
    assert ax.get_xlabel() == "x [m]" and ax.get_aspect() == 1.0
    _saves(fig, tmp_path, "grasp")
    fig = plot_grasp(model, replace(point), force_scale=0.002)  # object from its contacts
    assert not [p for p in fig.axes[0].patches if isinstance(p, Polygon)]
    _saves(fig, tmp_path, "grasp_contacts")
    with pytest.raises(ValueError, match="force_scale"):
        plot_grasp(model, point, force_scale=-1.0)


def test_sweep_plot_marks_the_sign_changes_on_twin_axes(tmp_path):
    sw = sweep(_toy(), None, "kpas", np.linspace(-120.0, 20.0, 401))
    fig = plot_sweep(sw)
    assert len(fig.axes) == 2
    ax, ax2 = fig.axes
    assert ax2.get_ylabel() == "exact decay rate σ [1/s]"
    vertical = [ln for ln in ax.get_lines() if ln.get_linestyle() in (":", "-.")]
    assert len(vertical) == len(sw.sign_changes("margin")) + len(sw.sign_changes("decay_rate"))
    assert len(vertical) == 4
    np.testing.assert_allclose(sorted(ln.get_xdata()[0] for ln in vertical[:2]),
                               sw.sign_changes("margin"))  # fmt: skip
    _saves(fig, tmp_path, "sweep")


def test_region_plot_numbers_each_region_and_outlines_it(tmp_path):
    s = np.arange(24) / 24
    mask = np.zeros((24, 24), dtype=bool)
    mask[np.ix_([22, 23, 0, 1, 2], range(3, 9))] = True  # wraps through s1 = 0
    mask[10:14, 14:20] = True
    fig = plot_regions(s, s, mask)
    (ax,) = fig.axes
    assert sorted(t.get_text() for t in ax.texts) == ["1", "2"]
    assert any(isinstance(c, LineCollection) for c in ax.collections)
    assert "arc-length fraction" in ax.get_xlabel()
    _saves(fig, tmp_path, "regions_mask")
    margin = np.where(mask, 0.5, np.nan)
    fig = plot_regions(s, s, margin)
    assert len(fig.axes) == 2  # with a colour bar
    _saves(fig, tmp_path, "regions_margin")
    with pytest.raises(ValueError, match="must be"):
        plot_regions(s, s[:5], mask)


def test_region_plot_marks_a_designs_grasp_where_it_is(tmp_path):
    s, mask = _region_mask()
    fig = plot_regions(s, s, mask, marks=[(s[12], s[13], "design0's grasp")])
    ax = fig.axes[0]
    (star,) = [ln for ln in ax.lines if ln.get_marker() == "*"]
    np.testing.assert_allclose([star.get_xdata()[0], star.get_ydata()[0]], [s[12], s[13]])
    assert "design0's grasp" in [t.get_text() for t in ax.get_legend().get_texts()]
    _saves(fig, tmp_path, "regions_marked")


def _region_mask():
    mask = np.zeros((24, 24), dtype=bool)
    mask[10:16, 10:16] = True  # a 6 × 6 block
    mask[3, 20] = True  # a single cell
    return np.arange(24) / 24, mask


@pytest.mark.parametrize("kind", ["mask", "margin"])
def test_region_plot_legend_clears_the_title_the_map_and_the_colour_bar(kind, tmp_path):
    s, mask = _region_mask()
    z = mask if kind == "mask" else np.where(mask, 0.5, np.nan)
    fig = plot_regions(s, s, z, title="grasp regions of the ellipse")
    renderer = _drawn(fig)
    ax = fig.axes[0]
    legend = ax.get_legend().get_window_extent(renderer)
    assert ax.get_title() == "grasp regions of the ellipse"
    assert not legend.overlaps(ax.title.get_window_extent(renderer))
    assert not legend.overlaps(ax.get_window_extent(renderer))
    for other in fig.axes[1:]:  # the colour bar
        assert not legend.overlaps(other.get_tightbbox(renderer))
    # inside the figure
    assert legend.x1 <= fig.bbox.x1 + 1 and legend.y1 <= fig.bbox.y1 + 1
    _saves(fig, tmp_path, f"regions_legend_{kind}")


def test_region_plot_numbers_a_single_cell_beside_it_and_outlines_it(tmp_path):
    s, mask = _region_mask()
    fig = plot_regions(s, s, mask)
    renderer = _drawn(fig)
    (ax,) = [a for a in fig.axes if a.get_legend() is not None]
    texts = {t.get_text(): t for t in ax.texts}
    assert sorted(texts) == ["1", "2"]
    big = stable_regions(mask).regions[0]
    i, j = big.interior_cell
    assert texts["1"].get_position() == (s[i], s[j])  # a big region: number on its cell
    single = texts["2"]  # the single cell (3, 20): number beside it, a leader line to it
    assert single.xy == (s[3], s[20]) and single.arrow_patch is not None
    step = 1 / 24
    cell = Bbox(ax.transData.transform([[s[3] - step / 2, s[20] - step / 2],
                                        [s[3] + step / 2, s[20] + step / 2]]))  # fmt: skip
    assert not single.get_bbox_patch().get_window_extent(renderer).overlaps(cell)
    (outline,) = [p for p in ax.patches if p.get_label() == "_single cell"]
    np.testing.assert_allclose([*outline.get_xy(), outline.get_width(), outline.get_height()],
                               [s[3] - step / 2, s[20] - step / 2, step, step])  # fmt: skip
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert "single-cell region" in labels
    _saves(fig, tmp_path, "regions_single_cell")
    fig, ax = plt.subplots()
    assert plot_regions(s, s, mask, ax=ax) is fig


def test_coverage_plot_marks_the_best_cell_in_one_and_two_dimensions(tmp_path):
    x, y = np.linspace(0.3, 0.7, 5), np.linspace(0.2, 0.5, 4)
    cov = np.arange(20.0).reshape(5, 4)
    fig = plot_coverage(cov, ["link1_length [m]", "link2_length [m]"], [x, y])
    ax = fig.axes[0]
    (best,) = [p for p in ax.patches if isinstance(p, Rectangle) and p.get_label() == "best cell"]
    np.testing.assert_allclose(best.get_xy(), (0.7 - 0.05, 0.5 - 0.05))
    assert len(ax.texts) == 20 and ax.get_ylabel() == "link2_length [m]"
    _saves(fig, tmp_path, "coverage_2d")
    fig = plot_coverage(cov[:, 0], "link1_length [m]", x)
    bars = fig.axes[0].patches
    assert len(bars) == 5 and bars[4].get_hatch() == "//"
    _saves(fig, tmp_path, "coverage_1d")
    with pytest.raises(ValueError, match="axis"):
        plot_coverage(cov, ["a"], [x])


def test_simulation_plot_draws_each_coordinate_and_the_two_envelopes():
    from codesign.plots import plot_simulation

    t = np.linspace(0.0, 0.5, 101)
    dev = np.column_stack([1e-4 * np.exp(-4 * t) * np.cos(40 * t), 2e-3 * np.exp(-4 * t)])
    fig = plot_simulation(t, dev, ["x [m]", "theta [rad]"], 4.1, 4.0, "decays")
    ax = fig.axes[0]
    labels = [line.get_label() for line in ax.get_lines()]
    assert labels[:2] == ["x [m]", "theta [rad]"]
    envelope = next(line for line in ax.get_lines() if line.get_label().startswith("eigen"))
    np.testing.assert_allclose(envelope.get_ydata()[-1], np.exp(-4.0 * 0.5), rtol=1e-12)
    theta = ax.get_lines()[1]  # peak envelope, normalised by its own largest deviation
    np.testing.assert_allclose(theta.get_ydata(), np.exp(-4 * theta.get_xdata()), rtol=1e-12)
    fitted = next(line for line in ax.get_lines() if line.get_label().startswith("fitted"))
    assert fitted.get_linestyle() != envelope.get_linestyle()  # both visible where they agree
    assert fitted.get_zorder() > envelope.get_zorder() > ax.get_lines()[0].get_zorder()


def test_simulation_plot_of_a_fast_oscillation_draws_its_envelope_not_a_band():
    from codesign.plots import plot_simulation

    # 2 kHz decaying at 0.2 1/s over 15 s, 2000 samples: ~15 periods per sample step
    t = np.linspace(0.0, 15.0, 2000)
    dev = 1e-8 * np.exp(-0.2 * t) * np.cos(2 * np.pi * 2003.3 * t)
    fig = plot_simulation(t, dev[:, None], ["x [m]"], 0.2, 0.2, "decays", period=1 / 2003.3)
    line = fig.axes[0].get_lines()[0]
    x, y = line.get_xdata(), line.get_ydata()
    assert len(x) <= 60  # one marker per window, not every sample
    # the peaks follow exp(−σ t) within the sampling's phase scatter: no band down to zero
    ratio = y / np.exp(-0.2 * x)
    assert np.all(ratio > 0.8) and np.all(ratio < 1.05)


def test_simulation_plot_names_an_inconclusive_reason_and_a_coordinate_that_barely_moved():
    from codesign.plots import plot_simulation

    t = np.linspace(0.0, 1.0, 200)
    dev = np.column_stack([np.exp(-t), 1e-9 * np.sin(50 * t)])
    fig = plot_simulation(t, dev, ["dx [m]", "dy [m]"], 1.0, 1.0, "inconclusive",
                          note="1 s simulated of the 3 s needed")  # fmt: skip
    ax = fig.axes[0]
    labels = [line.get_label() for line in ax.get_lines()]
    assert labels[0] == "dx [m]" and "dy [m]" not in labels
    title = ax.get_title()
    assert "inconclusive" in title and "3 s needed" in title and "dy [m]" in title
    with pytest.raises(ArgumentError, match="plot_simulation"):
        plot_simulation(t, dev, ["x [m]"], 4.1, 4.0)


# ---------------------------------------------------------------------------
# gain-section frames: bounds, crops, legends, colour
# ---------------------------------------------------------------------------


def _data_points(ax, artist) -> np.ndarray:
    """Points along what ``artist`` draws, in data coordinates (segments sampled finely)."""
    if isinstance(artist, Line2D):
        polylines = [np.asarray(artist.get_xydata(), dtype=float)]
    elif isinstance(artist, Patch):  # its outline, from display back to data coordinates
        polylines = [ax.transData.inverted().transform(artist.get_verts())]
    else:
        polylines = [p.vertices for p in artist.get_paths()]
    points = []
    for xy in polylines:
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        points.append(xy)
        if len(xy) > 1:
            t = np.linspace(0.0, 1.0, 51)[:, None, None]
            points.append(((1 - t) * xy[:-1] + t * xy[1:]).reshape(-1, 2))
    return np.concatenate(points) if points else np.zeros((0, 2))


def _visible(ax, artist) -> bool:
    """Whether any point ``artist`` draws lies within the axes' limits."""
    (x0, x1), (y0, y1) = sorted(ax.get_xlim()), sorted(ax.get_ylim())
    tx, ty = 1e-9 * (x1 - x0), 1e-9 * (y1 - y0)
    p = _data_points(ax, artist)
    inside = (
        (x0 - tx <= p[:, 0]) & (p[:, 0] <= x1 + tx) & (y0 - ty <= p[:, 1]) & (p[:, 1] <= y1 + ty)
    )
    return bool(np.any(inside))


def _drawn_labels(ax) -> list[str]:
    """Labels of the labelled lines, collections and patches that show inside the axes."""
    kinds = (Line2D, Collection, Patch)
    return [a.get_label() for a in ax.get_children()
            if isinstance(a, kinds) and a is not ax.patch and a.get_label()
            and not a.get_label().startswith("_") and _visible(ax, a)]  # fmt: skip


def _bounded_toy():
    """The cross-shaped certified region of tests/test_maps.py: C = 10, B = 6, K = 70."""
    return _toy(c=30.0, gains=(10.0, -20.0, 1.0, 0.0))


def test_stable_frame_stays_within_gain_bounds_or_draws_them(tmp_path):
    aff = _bounded_toy()
    bounds = ((-60.0, 60.0), (-1.0, 1.0))  # [N·m/rad], [N·m·s/rad]
    gmap = gain_section(aff, None, frame="stable", bounds=bounds, resolution=41)
    fig = plot_gain_section(gmap)
    ax = fig.axes[0]
    # the frame ends within 10 % of the bounds' width beyond them
    for (lo, hi), (b_lo, b_hi) in zip((ax.get_xlim(), ax.get_ylim()), bounds, strict=True):
        room = 0.1 * (b_hi - b_lo)
        assert b_lo - room - 1e-9 <= lo < hi <= b_hi + room + 1e-9
    # it runs past them (on kpas below, on kdas both ways), so the bounds are drawn …
    (box,) = [p for p in ax.patches if p.get_label() == "gain bounds"]
    corners = ax.transData.inverted().transform(box.get_verts())
    np.testing.assert_allclose(corners.min(axis=0), [-60.0, -1.0], atol=1e-9)
    np.testing.assert_allclose(corners.max(axis=0), [60.0, 1.0], atol=1e-9)
    assert box.get_linestyle() != "solid" and box.get_facecolor()[3] == 0.0  # dashed, unfilled
    assert "gain bounds" in [t.get_text() for t in ax.get_legend().get_texts()]
    # … and it is said
    (note,) = [t.get_text() for t in fig.findobj(Text) if "extends beyond" in t.get_text()]
    assert "gain bounds" in " ".join(note.split()) and "kpas" in note and "kdas" in note
    _saves(fig, tmp_path, "section_bounds")
    # bounds around the whole frame: no rectangle in view, no legend entry, no note
    wide = gain_section(aff, None, frame="stable", bounds=((-1e3, 1e3), (-1e3, 1e3)),
                        resolution=21)  # fmt: skip
    ax = plot_gain_section(wide).axes[0]
    assert "gain bounds" not in [t.get_text() for t in ax.get_legend().get_texts()]
    assert not any("extends beyond" in t.get_text() for t in ax.figure.findobj(Text))


def test_crop_is_stated_in_the_figure(tmp_path):
    gmap = gain_section(_bounded_toy(), None, resolution=61)  # the default frame crops kdas
    assert gmap.framing.crop[0] == 1.0 and gmap.framing.crop[1] < 1.0
    fig = plot_gain_section(gmap)
    ax = fig.axes[0]
    (text,) = [t for t in fig.findobj(Text) if "cropped" in t.get_text()]
    words = " ".join(text.get_text().split()).replace("−", "-")
    lo, hi = (float(v) for v in re.search(r"kdas cropped to \[(\S+), (\S+)\]", words).groups())
    np.testing.assert_allclose([lo, hi], ax.get_ylim(), rtol=1e-3)  # the axes' own limits
    assert "N·m·s/rad" in words
    share = float(re.search(r"the certified region fills (\d+)% of the frame", words).group(1))
    assert abs(share / 100 - gmap.certified.mean()) < 0.05  # the share of the drawn grid
    # why the uncropped range was so tall: the region's kdas edges through the design, which
    # tests/test_maps.py has in closed form: ±(K B² − C²) / (B |C|)
    K, B, C = 70.0, 6.0, 10.0
    edge = (K * B**2 - C**2) / (B * abs(C))
    edges = re.search(r"its edges along kdas are at (\S+) and (\S+), outside the frame", words)
    np.testing.assert_allclose([float(v) for v in edges.groups()], [-edge, edge], rtol=1e-3)
    renderer = _drawn(fig)
    box, page = text.get_window_extent(renderer), fig.bbox
    assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0 and box.y1 <= page.y1
    _saves(fig, tmp_path, "section_crop")
    uncropped = gain_section(_bounded_toy(), None, ranges=((-120.0, 40.0), (-5.0, 5.0)),
                             resolution=21)  # fmt: skip
    assert not any("cropped" in t.get_text() for t in plot_gain_section(uncropped).findobj(Text))


_LEGEND_CASES = {
    "framed": lambda: gain_section(_bounded_toy(), None, resolution=41),
    # inside both regions: no edge crosses the frame, no bar reaches an edge
    "inside": lambda: gain_section(
        _toy(), None, ranges=((-60.0, -40.0), (-2.0, 2.0)), resolution=21
    ),
    # the design and the certified edges outside the frame
    "off design": lambda: gain_section(
        _toy(), None, ranges=((-30.0, 20.0), (5.0, 25.0)), resolution=21
    ),
    "bounds in view": lambda: gain_section(
        _bounded_toy(), None, frame="stable", resolution=41, bounds=((-60.0, 60.0), (-1.0, 1.0))
    ),
    "bounds around": lambda: gain_section(
        _bounded_toy(), None, frame="auto", resolution=21, bounds=((-1e4, 1e4), (-1e4, 1e4))
    ),
}


@pytest.mark.parametrize("colour", ["region", "margin", "decay"])
@pytest.mark.parametrize("case", list(_LEGEND_CASES))
def test_legend_lists_only_drawn_artists(case, colour):
    fig = plot_gain_section(_LEGEND_CASES[case](), colour=colour)
    ax = fig.axes[0]
    legend = ax.get_legend()
    texts = [t.get_text() for t in legend.get_texts()]
    assert len(texts) == len(legend.legend_handles) == len(set(texts))
    drawn = _drawn_labels(ax)
    assert set(texts) == set(drawn), (texts, drawn)  # nothing listed undrawn, nothing left out
    if case == "inside":
        assert not any("edge" in t for t in texts) and "design" in texts
    if case == "off design":
        assert "design" not in texts
    if case == "bounds in view":
        assert "gain bounds" in texts
    if case == "bounds around":
        assert "gain bounds" not in texts and any(p.get_label() == "gain bounds"
                                                  for p in ax.patches)  # fmt: skip


def _toy_sigma_and_margin(c, gains, kpas, kdas):
    """σ from numpy's eigenvalues of A and the criterion margin in closed form (D = I)."""
    kps, _, kds, _ = gains
    K, B = 60.0 + kps, 5.0 + kds
    Kp = K * np.eye(2) + (c + kpas) * J
    Kd = B * np.eye(2) + kdas * J
    A = np.block([[np.zeros((2, 2)), np.eye(2)], [-Kp, -Kd]])
    sigma = -np.max(np.linalg.eigvals(A).real)
    gamma, delta = abs(c + kpas), abs(kdas)
    return sigma, 1.0 - (gamma**2 + B * gamma * delta) / (K * B**2)


def test_map_colours_the_decay_rate_with_a_labelled_colourbar(tmp_path):
    c, gains = 50.0, (0.0, -50.0, 0.0, 0.0)
    gmap = gain_section(_toy(c, gains), None, ranges=((-120.0, 20.0), (-25.0, 25.0)),
                        resolution=(41, 31))  # fmt: skip
    for colour, label in (("decay", "exact decay rate σ [1/s]"),
                          ("margin", "criterion margin m [-], clipped to [−1, 1]")):  # fmt: skip
        fig = plot_gain_section(gmap, colour=colour)
        ax, bar = fig.axes
        assert bar.get_xlabel() == label  # the colour bar, below the axes
        (mesh,) = [a for a in ax.collections if isinstance(a, QuadMesh)]
        shown = np.asarray(mesh.get_array()).reshape(31, 41)  # rows: kdas, columns: kpas
        x, y = gmap.values
        for i, j in ((0, 0), (20, 15), (40, 30), (7, 22)):
            sigma, m = _toy_sigma_and_margin(c, gains, x[i], y[j])
            if colour == "decay":
                np.testing.assert_allclose(shown[j, i], sigma, rtol=1e-9, atol=1e-9)
            else:
                np.testing.assert_allclose(shown[j, i], np.clip(m, -1.0, 1.0), atol=1e-9)
        assert mesh.get_cmap().name == "viridis"
        if colour == "decay":  # both signs: zero sits mid-bar
            assert shown.min() < 0.0 < shown.max() and mesh.norm(0.0) == pytest.approx(0.5)
        # the region outlines stay on top of the image
        lines = [a for a in ax.collections if isinstance(a, ContourSet) and not a.filled]
        assert {tuple(cs.levels) for cs in lines} == {(0.0,)} and len(lines) == 2
        assert all(cs.get_zorder() >= mesh.get_zorder() for cs in lines)
        order = ax.get_children()
        assert all(order.index(cs) > order.index(mesh) for cs in lines)
        assert not any(isinstance(a, ContourSet) and a.filled for a in ax.collections)
        _saves(fig, tmp_path, f"section_{colour}")
    with pytest.raises(ArgumentError, match="colour must be one of region, margin, decay"):
        plot_gain_section(gmap, colour="rainbow")


def test_plot_served_draws_a_bar_per_served_object_and_names_the_others():
    from codesign.errors import ArgumentError
    from codesign.plots import plot_served

    fig = plot_served(["a", "b", "c"], [0.5, np.nan, 0.9], [40.0, np.nan, 80.0],
                      [True, False, True], ["decays", "", "grows"])  # fmt: skip
    ax_m, ax_s = fig.axes[:2]
    widths = [p.get_width() for p in ax_m.patches]
    assert widths == [0.5, 0.0, 0.9]
    assert [p.get_width() for p in ax_s.patches] == [40.0, 0.0, 80.0]
    assert [p.get_hatch() for p in ax_m.patches] == ["//", None, None]  # only "decays" hatched
    assert [t.get_text() for t in ax_m.texts] == ["not served"]
    assert [t.get_text() for t in ax_m.get_yticklabels()] == ["a", "b", "c"]
    with pytest.raises(ArgumentError, match="one margin"):
        plot_served(["a", "b"], [0.5], [1.0], [True])
