"""Tests of codesign.app.thresholds: the natural-compliance paper's trapezoid and its sweep.

The thresholds are checked against the independent reference of
``tests/reference.py``: its own linearisation of the same geometry (pads,
contact points and normals from :func:`trapezoid_grasp`), with the loading
slope for a force angle φ from docs/theory/contact.rst (``c = tan φ · (2 − ν)/(2(1 − ν))``,
the sign of each contact's tangent), its own criterion and eigenvalues. Kp is
affine in the slopes (both Walton terms are linear in c at a fixed overlap), so
the reference linearises twice per geometry and sweeps φ exactly. A project
threshold is the first grid angle that is not stable (certified); it must be
the grid point at or just above the reference's own zero, found by brentq.
"""

import math
from dataclasses import replace
from functools import cache
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from reference import Reference, criterion
from scipy.optimize import brentq

from codesign import study
from codesign.app import thresholds as thr  # the module under test (one import, easy to move)
from codesign.contact import aluminium_6063_t5

matplotlib.use("Agg")

LAW = aluminium_6063_t5()  # b_n = 1, b_t = 0.01 N·s/m (the published damping)
WB, WT, R, DN, RHO, THICK = 0.06, 0.04, 0.01, 1e-6, 2700.0, 0.01  # the study's values
ASPECTS = (0.5, 2 / 3, 1.0, 2.0)
HEIGHTS = (0.25, 0.5, 0.75)
PHIS = np.unique(np.concatenate([[0.0], np.geomspace(1e-4, 0.1, 31), np.arange(0, 40.01, 0.1)]))
STUDY = Path(__file__).resolve().parents[1] / "studies" / "two_finger_trapezoid.toml"
STABILITY_RTOL = 1e-12  # σ > 1e-12·max|λ| counts as stable (the sweep's rounding rule)
_J = np.array([[0.0, -1.0], [1.0, 0.0]])


@pytest.fixture(scope="module")
def curves():
    return thr.threshold_curves(
        LAW, ASPECTS, HEIGHTS, PHIS, width_bottom=WB, width_top=WT, pad_radius=R, dn=DN,
        density=RHO, thickness=THICK,
    )  # fmt: skip


def _grasp(aspect, s, phi_deg):
    return thr.trapezoid_grasp(
        LAW, WB, WT, aspect * WB, s, R, DN, math.radians(phi_deg), RHO, THICK
    )


class _ReferenceSweep:
    """The reference's (D, Kp(φ), Kd) of one trapezoid geometry, Kp affine in tan φ."""

    def __init__(self, aspect, s):
        model, point = _grasp(aspect, s, 0.0)
        _, loaded = _grasp(aspect, s, 1.0)
        ref = Reference(model.topology, model.contact_law)
        nu = LAW.nu
        signs = np.sign(loaded.slopes)
        self.c_per_tan = (2 - nu) / (2 * (1 - nu))  # tan φ = 2c(1 − ν)/(2 − ν) (theory: contact)
        base = ref.linearize(replace(point, slopes=np.zeros(2)))
        unit = ref.linearize(replace(point, slopes=signs * self.c_per_tan))
        self.D, self.Kd, self.K0, self.K1 = base.D, base.Kd, base.Kp, unit.Kp - base.Kp
        self._exact = {}

    def system(self, phi_deg):
        return self.D, self.K0 + math.tan(math.radians(phi_deg)) * self.K1, self.Kd

    def margin(self, phi_deg):
        return criterion(*self.system(phi_deg)).margin

    def stability(self, phi_deg):
        """σ − 1e-12·max|λ|: positive iff stable by the sweep's rounding rule [1/s]."""
        D, Kp, Kd = self.system(phi_deg)
        n = D.shape[0]
        A = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-np.linalg.solve(D, Kp), -np.linalg.solve(D, Kd)]])  # fmt: skip
        lam = np.linalg.eigvals(A)
        return -lam.real.max() - STABILITY_RTOL * np.abs(lam).max()

    def criterion_threshold(self):
        """The reference margin's zero in φ [deg] (m(0) = 1; m(0.1°) < 0 for this damping)."""
        assert self.margin(0.0) == pytest.approx(1.0) and self.margin(0.1) < 0
        return brentq(lambda x: max(self.margin(x), -1.0), 0.0, 0.1, xtol=1e-12)

    def exact_threshold(self, grid):
        """First loss of stability on ``grid`` refined by brentq [deg] (nan if none)."""
        key = tuple(grid)
        if key in self._exact:
            return self._exact[key]
        values = np.array([self.stability(x) for x in grid])
        lost = np.flatnonzero(values <= 0)
        j = lost[0] if lost.size else None
        found = math.nan if j is None else brentq(self.stability, grid[j - 1], grid[j], xtol=1e-10)
        self._exact[key] = found
        return found


@cache
def _reference(aspect, s):
    return _ReferenceSweep(aspect, s)


def _assert_threshold_on_grid(project, reference, grid, what):
    """The project's threshold is the first grid angle at or beyond the reference's zero.

    NaN (stable over the whole grid) must be NaN for both.
    """
    if np.isnan(project) or np.isnan(reference):
        assert np.isnan(project) and np.isnan(reference), (what, project, reference)
        return
    j = int(np.searchsorted(grid, project))
    assert grid[j] == project, (what, project)
    assert grid[j - 1] < reference <= grid[j] + 1e-9, (what, grid[j - 1], reference, project)


# ---------------------------------------------------------------------------
# the grasp
# ---------------------------------------------------------------------------


def test_zero_angle_grasp_is_an_equilibrium_with_the_closed_form_symmetric_stiffness():
    """c = 0 on flat edges: Kp is the Hessian of the contact energy, worked by hand.

    Contact on a flat edge (body point p, outward normal ν, pad centre y fixed):
    δn = r − ν(θ)ᵀ(y − d) + νᵀp, so ∇δn = (ν, −(Ĵν)ᵀy) and ∇²δn has the entries
    ∂²/∂d∂θ = Ĵν, ∂²/∂θ² = νᵀy; δt = −tᵀ(d + R(θ)p − p), ∇δt = −(t, tᵀĴp).
    With f_t = 0: Kp = Σ k_nn ∇δn∇δnᵀ + k_tt ∇δt∇δtᵀ + f_n ∇²δn (symmetric), with
    the natural-compliance paper's aluminium (G = 25.86 GPa, ν = 0.33) in docs/theory/contact.rst's
    constants ``k_nn = 3/2 k_n √δ``, ``k_tt = k_t √δ``, ``k_n = 8G√r/(3(1−ν))``,
    ``k_t = 16G√r/(3(2−ν))`` (flat edge: R = r).
    """
    assert (LAW.G, LAW.nu) == (25.86e9, 0.33)  # the natural-compliance paper's published material
    k_n = 8 * 25.86e9 * math.sqrt(R) / (3 * (1 - 0.33))
    k_t = 16 * 25.86e9 * math.sqrt(R) / (3 * (2 - 0.33))
    k_nn, k_tt, f_n = 1.5 * k_n * math.sqrt(DN), k_t * math.sqrt(DN), k_n * DN**1.5
    model, point = _grasp(2 / 3, 0.5, 0.0)
    lin = model.linearize(point)
    Kp = np.zeros((3, 3))
    pads = point.dims.reshape(2, 2)
    for p, nu, y in zip(point.geometry.points, point.geometry.normals, pads, strict=True):
        t = _J @ (-nu)
        g_n = np.array([*nu, -(_J @ nu) @ y])
        g_t = -np.array([*t, t @ _J @ p])
        H = np.zeros((3, 3))
        H[:2, 2] = H[2, :2] = _J @ nu
        H[2, 2] = nu @ y
        Kp += k_nn * np.outer(g_n, g_n) + k_tt * np.outer(g_t, g_t) + f_n * H
    np.testing.assert_allclose(lin.Kp, Kp, rtol=1e-9, atol=1e-9 * np.abs(Kp).max())
    np.testing.assert_allclose(lin.Kp, lin.Kp.T, atol=1e-12 * np.abs(Kp).max())
    np.testing.assert_allclose(lin.residual, 0.0, atol=1e-12 * f_n)
    # the balancing wrench is the normal forces' vertical part: 2 f_n sin(lean)
    lean = math.atan((WB - WT) / (2 * (2 / 3) * WB))
    np.testing.assert_allclose(point.wrench, [0.0, 2 * f_n * math.sin(lean), 0.0], rtol=1e-9)


def test_contacts_carry_the_requested_angle_and_the_lean_angle_needs_no_wrench():
    """By the reference's Hertz–Walton forces: f_t/f_n = tan φ, both f_t upward, mirror
    symmetric, and the grasp is an equilibrium (the reference's residual vanishes)."""
    aspect = 2 / 3
    lean = math.degrees(math.atan((WB - WT) / (2 * aspect * WB)))  # 14.04° for the study
    for phi in (5.0, lean):
        model, point = _grasp(aspect, 0.3, phi)
        ref = Reference(model.topology, model.contact_law)
        contacts = ref.contacts(point.q, point.dims, point.geometry)
        f = ref.contact_forces(point.q, point)
        tan_phi = math.tan(math.radians(phi))
        np.testing.assert_allclose(np.abs(f[:, 1] / f[:, 0]), tan_phi, rtol=1e-10)
        forces = np.array([fn * c["n"] + ft * c["t"]
                           for (fn, ft), c in zip(f, contacts, strict=True)])  # fmt: skip
        assert np.all(f[:, 1] * np.array([c["t"][1] for c in contacts]) > 0)  # f_t push upward
        np.testing.assert_allclose(forces[0], forces[1] * [-1.0, 1.0], rtol=1e-12)
        np.testing.assert_allclose(ref.linearize(point).residual, 0.0, atol=1e-10 * f.max())
    # at φ = lean both contact forces are horizontal: the squeeze alone is in balance
    np.testing.assert_allclose(point.wrench, 0.0, atol=1e-9 * f.max())
    np.testing.assert_allclose(forces[:, 1], 0.0, atol=1e-9 * f.max())


# ---------------------------------------------------------------------------
# thresholds against the reference
# ---------------------------------------------------------------------------

CHECKED = [(a, s) for a in ASPECTS for s in HEIGHTS]  # (aspect ratio, contact height)


def test_criterion_thresholds_are_the_reference_margin_zeros(curves):
    """The first uncertified grid angle brackets the reference's zero of 1 − γ²/(αβ²) − …."""
    for aspect, s in CHECKED:
        a, h = ASPECTS.index(aspect), HEIGHTS.index(s)
        reference = _reference(aspect, s).criterion_threshold()
        _assert_threshold_on_grid(curves.criterion_threshold_deg[a, h], reference, PHIS,
                                  ("criterion", aspect, s))  # fmt: skip


def test_exact_thresholds_are_the_first_loss_of_stability_of_the_reference_eigenvalues(curves):
    """The first unstable grid angle brackets the reference's first zero of σ (brentq)."""
    for aspect, s in CHECKED:
        a, h = ASPECTS.index(aspect), HEIGHTS.index(s)
        reference = _reference(aspect, s).exact_threshold(PHIS)
        _assert_threshold_on_grid(curves.exact_threshold_deg[a, h], reference, PHIS,
                                  ("exact", aspect, s))  # fmt: skip


def test_criterion_threshold_never_exceeds_the_exact_threshold(curves):
    """The criterion is sufficient: on the sweep and on the reference."""
    crit, exact = curves.criterion_threshold_deg, curves.exact_threshold_deg
    assert np.all(np.isfinite(crit)), crit
    assert np.all(np.isnan(exact) | (crit <= exact)), (crit, exact)
    certified = curves.margin > 0
    assert np.all(curves.decay_rate[certified] > 0)
    for aspect, s in CHECKED:
        r = _reference(aspect, s)
        exact_ref = r.exact_threshold(PHIS)
        assert np.isnan(exact_ref) or r.criterion_threshold() < exact_ref


def test_each_exact_threshold_is_a_sign_change_of_the_reference_eigenvalues(curves):
    checked = 0
    for a, aspect in enumerate(curves.aspect_ratios):
        for h, s in enumerate(curves.contact_heights):
            changes = curves.sign_changes_deg[a][h]
            r = _reference(float(aspect), float(s))
            for k, phi in enumerate(changes):
                j = int(np.searchsorted(curves.phis_deg, phi))
                below = r.stability(curves.phis_deg[j - 1])
                above = r.stability(curves.phis_deg[j])
                if k % 2 == 0:  # loss of stability (φ = 0 is stable)
                    assert below > 0 >= above, (aspect, s, phi, below, above)
                else:  # recovery
                    assert above > 0 >= below, (aspect, s, phi, below, above)
                checked += 1
    assert checked >= 3


def test_published_damping_certifies_far_less_than_seed_001s_12_68_degrees_on_any_geometry():
    """The natural-compliance paper publishes "stable for φ < 12.68°" with damping 1 and 0.01 N·s/m.

    On the reference, the criterion's threshold is below 1 % of that on every
    geometry of the sweep (the theory pages: φ* ≈ 0.003°), while the exact threshold
    depends on the (lost) geometry: below 12.68° for some aspect ratios and
    contact heights, beyond it (or stable over the whole 0–40° grid) for others.
    So the published number is neither the criterion's nor a geometry-free exact
    value.
    """
    assert thr.SEED_001_THRESHOLD_DEG == 12.68  # the natural-compliance paper, §V
    exact = []
    for aspect, s in CHECKED:
        r = _reference(aspect, s)
        assert r.criterion_threshold() < 0.01 * 12.68
        exact.append(r.exact_threshold(PHIS))
    exact = np.array(exact)
    assert np.nanmin(exact) < 12.68
    assert np.nanmax(exact) > 12.68 and np.isnan(exact).any()


def test_plot_draws_the_computed_thresholds_and_the_seed_and_friction_lines(curves):
    import matplotlib.pyplot as plt

    before = dict(matplotlib.rcParams)
    fig = thr.plot_threshold_curves(curves)
    try:
        ax = fig.axes[0]
        lines = {line.get_label(): line for line in ax.get_lines()}
        assert len(lines) == 2 * len(HEIGHTS) + 2
        for h, s in enumerate(HEIGHTS):
            for kind, values in (("exact", curves.exact_threshold_deg),
                                 ("criterion", curves.criterion_threshold_deg)):  # fmt: skip
                line = lines[f"{kind}, contact at {s:.2f} h"]
                np.testing.assert_array_equal(line.get_xdata(), ASPECTS)
                np.testing.assert_array_equal(line.get_ydata(), values[:, h])
        published = lines["the natural-compliance paper (not reproducible)"]
        np.testing.assert_allclose(published.get_ydata(), 12.68)
        friction = math.degrees(math.atan(LAW.mu))  # atan 0.3 = 16.70°
        np.testing.assert_allclose(lines["friction cone atan μ"].get_ydata(), friction)
        assert ax.get_yscale() == "log"
        assert dict(matplotlib.rcParams) == before
    finally:
        plt.close(fig)


def test_study_curves_read_the_trapezoid_and_material_from_the_toml():
    s = study.load(STUDY)
    grid = np.arange(0, 12.01, 0.1)
    curves = thr.study_threshold_curves(s, aspect_ratios=[2 / 3], contact_heights=[0.5],
                                        phis_deg=grid)  # fmt: skip
    assert (curves.width_bottom, curves.width_top) == pytest.approx((0.06, 0.04))
    assert curves.friction_angle_deg == pytest.approx(math.degrees(math.atan(0.3)), abs=1e-12)
    assert curves.lean_deg[0] == pytest.approx(math.degrees(math.atan(10 / 40)))
    reference = _reference(2 / 3, 0.5).exact_threshold(grid)
    _assert_threshold_on_grid(curves.exact_threshold_deg[0, 0], reference, grid, "study")


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"contact_height": 1.2}, "contact_height"),
        ({"dn": -1e-6}, "dn"),
        ({"width_top": WB}, "width_top"),
        ({"pad_radius": 0.0}, "pad_radius"),
    ],
)
def test_bad_grasp_input_raises_value_error_naming_the_parameter(kwargs, match):
    args = dict(width_bottom=WB, width_top=WT, height=0.04, contact_height=0.5, pad_radius=R,
                dn=DN, phi=0.0, density=RHO, thickness=THICK) | kwargs  # fmt: skip
    with pytest.raises(ValueError, match=match):
        thr.trapezoid_grasp(LAW, **args)


def test_non_increasing_angle_grid_is_rejected():
    with pytest.raises(ValueError, match="phis_deg"):
        thr.threshold_curves(LAW, [1.0], [0.5], [0.0, 2.0, 1.0])


@pytest.mark.slow
def test_cli_thresholds_writes_the_table_and_the_curves(tmp_path, capsys):
    from codesign.cli import main

    assert main(["thresholds", str(STUDY), "--out", str(tmp_path)]) == 0
    rows = (tmp_path / "two_finger_trapezoid_thresholds.csv").read_text().splitlines()
    assert rows[0] == (
        "aspect_ratio [-],contact_height [-],criterion_threshold [deg],exact_threshold [deg],note"
    )
    for row in (r.split(",") for r in rows[1:]):  # an empty threshold always says why
        assert row[2] != "" or "certified on the whole grid" in row[4], row
        assert row[3] != "" or "stable on the whole grid" in row[4], row
    # the study's own geometry (aspect 0.667, contacts at mid-height), on the CLI's grid
    own = [r.split(",") for r in rows[1:] if r.startswith("0.6667,0.5,")]
    assert own, rows
    grid = thr.default_phis_deg()
    reference = _reference(2 / 3, 0.5)
    _assert_threshold_on_grid(float(own[0][3]), reference.exact_threshold(grid), grid, "cli")
    np.testing.assert_allclose(float(own[0][2]), grid[np.searchsorted(grid,
                               reference.criterion_threshold())], rtol=1e-6)  # fmt: skip
    assert (tmp_path / "two_finger_trapezoid_thresholds.png").stat().st_size > 0
    assert "files in" in capsys.readouterr().out
