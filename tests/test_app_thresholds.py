"""Tests of codesign.app.thresholds: the seed-001 trapezoid grasp and its threshold sweep."""

import math

import matplotlib
import numpy as np
import pytest

from codesign import study
from codesign.app import thresholds
from codesign.contact import aluminium_6063_t5

matplotlib.use("Agg")

LAW = aluminium_6063_t5()  # b_n = 1, b_t = 0.01 N·s/m (the published damping)
WB, WT, R, DN, RHO, THICK = 0.06, 0.04, 0.01, 1e-6, 2700.0, 0.01  # the study's values
ASPECTS = (0.5, 2 / 3, 1.0, 2.0)
HEIGHTS = (0.25, 0.5, 0.75)
PHIS = np.unique(np.concatenate([[0.0], np.geomspace(1e-4, 0.1, 31), np.arange(0, 40.01, 0.1)]))
_J = np.array([[0.0, -1.0], [1.0, 0.0]])


@pytest.fixture(scope="module")
def curves():
    return thresholds.threshold_curves(
        LAW, ASPECTS, HEIGHTS, PHIS, width_bottom=WB, width_top=WT, pad_radius=R, dn=DN,
        density=RHO, thickness=THICK,
    )  # fmt: skip


def _grasp(aspect, s, phi_deg):
    return thresholds.trapezoid_grasp(
        LAW, WB, WT, aspect * WB, s, R, DN, math.radians(phi_deg), RHO, THICK
    )


def test_zero_angle_grasp_is_an_equilibrium_with_the_closed_form_symmetric_stiffness():
    """c = 0 on flat edges: Kp is the Hessian of the contact energy, worked by hand.

    Contact on a flat edge (body point p, outward normal ν, pad centre y fixed):
    δn = r − ν(θ)ᵀ(y − d) + νᵀp, so ∇δn = (ν, −(Ĵν)ᵀy) and ∇²δn has the entries
    ∂²/∂d∂θ = Ĵν, ∂²/∂θ² = νᵀy; δt = −tᵀ(d + R(θ)p − p), ∇δt = −(t, tᵀĴp).
    With f_t = 0: Kp = Σ k_nn ∇δn∇δnᵀ + k_tt ∇δt∇δtᵀ + f_n ∇²δn (symmetric).
    """
    model, point = _grasp(2 / 3, 0.5, 0.0)
    lin = model.linearize(point)
    k_tt, k_nn = LAW.stiffness(R, DN, 0.0)[0, 0], LAW.stiffness(R, DN, 0.0)[1, 1]
    f_n = LAW.normal_force(R, DN)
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
    np.testing.assert_allclose(point.wrench, [0.0, 2 * f_n * math.sin(lean), 0.0], atol=1e-12)


def test_contacts_carry_the_requested_angle_and_the_lean_angle_needs_no_wrench():
    aspect = 2 / 3
    lean = math.degrees(math.atan((WB - WT) / (2 * aspect * WB)))  # 14.04° for the study
    for phi in (5.0, lean):
        model, point = _grasp(aspect, 0.3, phi)
        contacts = model.contacts(point, point.q)
        np.testing.assert_allclose(np.abs(contacts.f_t / contacts.f_n), math.tan(math.radians(phi)))
        assert np.all(contacts.f_t * contacts.tangents[:, 1] > 0)  # both f_t push upward
        # mirror-symmetric about the vertical axis: left force = right force mirrored
        np.testing.assert_allclose(contacts.forces[0], contacts.forces[1] * [-1.0, 1.0])
        np.testing.assert_allclose(model.linearize(point).residual, 0.0, atol=1e-10)
    # at φ = lean both contact forces are horizontal: the squeeze alone is in balance
    np.testing.assert_allclose(point.wrench, 0.0, atol=1e-9)
    np.testing.assert_allclose(contacts.forces[:, 1], 0.0, atol=1e-9)


def test_criterion_threshold_never_exceeds_the_exact_threshold(curves):
    crit, exact = curves.criterion_threshold_deg, curves.exact_threshold_deg
    assert np.all(np.isfinite(crit)), crit
    assert np.all(np.isnan(exact) | (crit <= exact)), (crit, exact)
    # pointwise: every certified grasp has a positive decay rate
    certified = curves.margin > 0
    assert np.all(curves.decay_rate[certified] > 0)


def test_each_exact_threshold_is_a_sign_change_of_numpy_eigenvalues(curves):
    checked = 0
    for a, aspect in enumerate(curves.aspect_ratios):
        for h, s in enumerate(curves.contact_heights):
            changes = curves.sign_changes_deg[a][h]
            if np.isfinite(curves.exact_threshold_deg[a, h]):
                assert changes[0] == curves.exact_threshold_deg[a, h]
            for k, phi in enumerate(changes):
                j = int(np.searchsorted(curves.phis_deg, phi))
                below = _grasp(aspect, s, curves.phis_deg[j - 1])
                above = _grasp(aspect, s, curves.phis_deg[j])
                re_below = np.linalg.eigvals(below[0].linearize(below[1]).A).real.max()
                re_above = np.linalg.eigvals(above[0].linearize(above[1]).A).real.max()
                if k % 2 == 0:  # loss of stability (φ = 0 is stable)
                    assert re_below < 0 < re_above, (aspect, s, phi, re_below, re_above)
                else:  # recovery
                    assert re_above < 0 < re_below, (aspect, s, phi, re_below, re_above)
                checked += 1
    assert checked >= 3


def test_published_damping_certifies_only_a_tiny_angle_but_exact_stability_lasts(curves):
    # MODEL.md §6: criterion φ* ≈ 0.003°; measured 4e-4 … 8e-3° over the grid
    crit = curves.criterion_threshold_deg
    assert crit.max() < 0.1 and crit.min() > 1e-4, f"criterion thresholds {crit} [deg]"
    # the study's own trapezoid (h/wb = 2/3), contacts at mid-height: 9.3° on this grid
    a = int(np.argmin(np.abs(curves.aspect_ratios - 2 / 3)))
    exact = curves.exact_threshold_deg[a, 1]
    assert 5.0 < exact < 30.0, f"exact threshold {exact}° (MODEL.md: 9–25°)"
    assert 9.0 <= exact <= 9.5, f"exact threshold {exact}° for the study's trapezoid"
    assert 2e-3 < crit[a, 1] < 1e-2, f"criterion threshold {crit[a, 1]}°"


def test_plot_draws_both_thresholds_and_the_seed_reference(curves):
    import matplotlib.pyplot as plt

    before = dict(matplotlib.rcParams)
    fig = thresholds.plot_threshold_curves(curves)
    try:
        ax = fig.axes[0]
        labels = [line.get_label() for line in ax.get_lines()]
        assert "seed 001 (not reproducible)" in labels
        assert len(labels) == 2 * len(HEIGHTS) + 2
        ref = ax.get_lines()[labels.index("seed 001 (not reproducible)")]
        np.testing.assert_allclose(ref.get_ydata(), 12.68)
        assert ref.get_linestyle() == "--"
        assert dict(matplotlib.rcParams) == before
    finally:
        plt.close(fig)


def test_study_curves_read_the_trapezoid_and_material_from_the_toml():
    s = study.load("studies/two_finger_trapezoid.toml")
    curves = thresholds.study_threshold_curves(
        s, aspect_ratios=[2 / 3], contact_heights=[0.5], phis_deg=np.arange(0, 12.01, 0.1)
    )
    assert (curves.width_bottom, curves.width_top) == pytest.approx((0.06, 0.04))
    assert curves.friction_angle_deg == pytest.approx(16.699, abs=1e-3)  # atan 0.3
    assert curves.lean_deg[0] == pytest.approx(math.degrees(math.atan(10 / 40)))
    assert 9.0 <= curves.exact_threshold_deg[0, 0] <= 9.5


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
        thresholds.trapezoid_grasp(LAW, **args)


def test_non_increasing_angle_grid_is_rejected():
    with pytest.raises(ValueError, match="phis_deg"):
        thresholds.threshold_curves(LAW, [1.0], [0.5], [0.0, 2.0, 1.0])


def test_cli_thresholds_writes_the_table_and_the_curves(tmp_path, capsys):
    from pathlib import Path

    from codesign.cli import main

    study_path = Path(__file__).parents[1] / "studies" / "two_finger_trapezoid.toml"
    assert main(["thresholds", str(study_path), "--out", str(tmp_path)]) == 0
    rows = (tmp_path / "two_finger_trapezoid_thresholds.csv").read_text().splitlines()
    assert rows[0] == (
        "aspect_ratio [-],contact_height [-],criterion_threshold [deg],exact_threshold [deg],note"
    )
    for row in (r.split(",") for r in rows[1:]):  # an empty threshold always says why
        assert row[2] != "" or "certified on the whole grid" in row[4], row
        assert row[3] != "" or "stable on the whole grid" in row[4], row
    # the study's own geometry (aspect 0.667, contacts at mid-height): 9.0–9.5 degrees
    own = [r.split(",") for r in rows[1:] if r.startswith("0.6667,0.5,")]
    assert own and 9.0 < float(own[0][3]) < 9.5, own
    assert (tmp_path / "two_finger_trapezoid_thresholds.png").stat().st_size > 0
    assert "files in" in capsys.readouterr().out
