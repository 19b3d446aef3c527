"""The model against an independent reference: ``tests/reference.py`` (numpy, from the theory pages
(docs/theory/)).

The reference shares no code with ``codesign.model`` or ``codesign.kinematics``: it
builds the chains' kinematics, the contact frames, the Hertz–Walton forces at the
overlap's end points, Walton's tangential displacement, the object's and the
chain's balance and the criterion itself, and differentiates by complex step.
Both implementations are exact to rounding (automatic differentiation, complex
step), so they must agree to ~1e-14; the tolerance 1e-8 (relative to the largest
entry) leaves six decades for rounding in ill-scaled entries and is still
~1e-5 below the smallest physics error the mutation check injects (the overlap's
middle instead of its ends changes Kp's skew part by ~1 %).
"""

from __future__ import annotations

from types import SimpleNamespace

import h5py
import numpy as np
import pytest
from problems import RUBBER, all_models
from reference import Reference, criterion, random_equilibrium, rel_error

from codesign.contact import HertzWalton
from codesign.model import ContactGeometry, GraspPoint
from codesign.stability import criterion as project_criterion

TOL = 1e-8  # relative agreement of two exact differentiations (see the module docstring)
SCALED = HertzWalton(G=0.8e6, nu=0.3, mu=0.6, b_n=2e4, b_t=5e3, damping="scaled",
                     pairing="identical")  # fmt: skip
LAWS = {"rubber": RUBBER, "scaled-identical": SCALED}
MODELS = {law: all_models(LAWS[law]) for law in LAWS}
TOPOLOGIES = sorted(MODELS["rubber"])


def grasp_point(p) -> GraspPoint:
    """The model's grasp point with the fields of a reference point."""
    g = p.geometry
    return GraspPoint(q=p.q, dims=p.dims, gains=p.gains, slopes=p.slopes, mass=p.mass,
                      inertia=p.inertia, tau_star=p.tau_star, wrench=p.wrench, gravity=p.gravity,
                      geometry=ContactGeometry(g.points, g.normals, g.curvature))  # fmt: skip


def _equilibria(name, law, count=3, seed=0):
    model = MODELS[law][name]
    ref = Reference(model.topology, model.contact_law)
    rng = np.random.default_rng([seed, TOPOLOGIES.index(name)])
    return model, ref, [random_equilibrium(ref, rng) for _ in range(count)]


# ---------------------------------------------------------------------------
# the reference itself
# ---------------------------------------------------------------------------


def test_reference_complex_step_stiffness_equals_central_differences_of_its_forces():
    """The tool first: the reference's complex-step Kp is the slope of its own forces.

    Central differences with step h = 1e-3·min δn have truncation error
    ~h²·|Q'''| ~ 1e-6 relative for Hertz's δn^{3/2} at that step.
    """
    _model, ref, points = _equilibria("whole_arm_2r", "rubber", count=1)
    p = points[0]
    lin = ref.linearize(p)
    h = 1e-3 * min(c["dn"] for c in ref.contacts(p.q, p.dims, p.geometry))
    fd = np.empty_like(lin.Kp)
    for j in range(ref.n):
        e = np.zeros(ref.n)
        e[j] = h
        fd[:, j] = -(ref.elastic_force(p.q + e, p) - ref.elastic_force(p.q - e, p)) / (2 * h)
    assert rel_error(fd, lin.Kp) < 1e-5
    np.testing.assert_allclose(lin.residual, 0.0, atol=1e-9 * np.abs(lin.Kp).max() * h)


# ---------------------------------------------------------------------------
# linearisation at random equilibria, every topology, two laws
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("law", sorted(LAWS))
@pytest.mark.parametrize("name", TOPOLOGIES)
def test_kp_kd_and_d_equal_the_independent_reference_at_random_equilibria(name, law):
    """Hertz–Walton stiffness and damping, chain inertia, controller: all from the theory pages
    (docs/theory/).

    Each equilibrium is the reference's (it placed the contacts and balanced the
    object), so the model must also see zero residual and the same feed-forward τ*.
    """
    model, ref, points = _equilibria(name, law)
    for p in points:
        point = grasp_point(p)
        lin, want = model.linearize(point), ref.linearize(p)
        dn_max = max(c["dn"] for c in ref.contacts(p.q, p.dims, p.geometry))
        force_scale = dn_max * np.abs(want.Kp).max()
        np.testing.assert_allclose(lin.residual, 0.0, atol=TOL * force_scale)
        np.testing.assert_allclose(model.equilibrium(point).tau_star, ref.tau_star(p),
                                   rtol=TOL, atol=TOL * force_scale)  # fmt: skip
        assert rel_error(lin.Kp, want.Kp) < TOL, (lin.Kp, want.Kp)
        assert rel_error(lin.Kd, want.Kd) < TOL, (lin.Kd, want.Kd)
        assert rel_error(lin.D, want.D) < TOL, (lin.D, want.D)
        assert rel_error(lin.A, want.A) < TOL


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_contact_frames_forces_and_generalised_force_equal_the_reference_off_equilibrium(name):
    """Away from q* (and moving): overlaps, Walton displacements, end points, forces, Q."""
    model, ref, points = _equilibria(name, "rubber", count=2, seed=1)
    rng = np.random.default_rng(5)
    for p in points:
        point = grasp_point(p)
        dn_min = min(c["dn"] for c in ref.contacts(p.q, p.dims, p.geometry))
        q = p.q + 0.1 * dn_min * rng.standard_normal(ref.n)  # contacts stay closed
        qd = rng.standard_normal(ref.n) * 1e-2
        state = model.contacts(point, q)
        want = ref.contacts(q, p.dims, p.geometry)
        dts = ref.walton_dt(q, p)
        for i, c in enumerate(want):
            np.testing.assert_allclose(state.dn[i], c["dn"], rtol=1e-9)
            np.testing.assert_allclose(state.dt[i], dts[i], rtol=1e-7, atol=1e-12 * dn_min)
            np.testing.assert_allclose(state.normals[i], c["n"], atol=1e-12)
            np.testing.assert_allclose(state.object_points[i], c["x"], atol=1e-12)
            np.testing.assert_allclose(state.pad_points[i], c["y"], atol=1e-12)
            f_n, f_t = ref.law.elastic(c["R"], c["dn"], dts[i])
            np.testing.assert_allclose([state.f_n[i], state.f_t[i]], [f_n, f_t], rtol=1e-7,
                                       atol=1e-9 * abs(f_n))  # fmt: skip
        assert rel_error(model.force(point, q, qd), ref.force(q, qd, p)) < TOL


# ---------------------------------------------------------------------------
# the demo design, written to HDF5 and read back
# ---------------------------------------------------------------------------


@pytest.fixture(scope="module")
def demo_file(tmp_path_factory, whole_arm_design):
    """The whole-arm paper's design, written by ResultsWriter as a study run would."""
    from pathlib import Path

    from codesign.objects import Ellipse
    from codesign.results import ResultsWriter

    model, _problem, comb, result = whole_arm_design
    study = Path(__file__).resolve().parents[1] / "studies" / "whole_arm_ellipse.toml"
    path = tmp_path_factory.mktemp("reference") / "whole_arm_ellipse.h5"
    with ResultsWriter(path, study.read_text(), "whole_arm_ellipse") as out:
        out.write_object("ellipse", Ellipse(0.12, 0.08).sample(16), mass=comb.mass,
                         inertia=comb.inertia, pose=comb.pose, gravity=comb.gravity)  # fmt: skip
        out.write_design("design0", result, model, scenario="ellipse")
        out.complete()
    return path


def _read_design(path, design):
    """The grasp, the law and the stored matrices from the file alone (h5py, no codesign)."""
    with h5py.File(path, "r") as f:
        g = f["designs"][design]
        c = g["contacts"]
        o = f["object"][g.attrs["scenario"]]
        law = {k.removeprefix("law_"): v for k, v in c.attrs.items() if k.startswith("law_")}
        law = {k: v.item() if hasattr(v, "item") else v for k, v in law.items()}
        law["law"] = c.attrs["law"]
        point = SimpleNamespace(
            q=g["q"][()], dims=g["dims"][()], gains=g["gains"][()], tau_star=g["tau_star"][()],
            slopes=c["c"][()], mass=float(o["mass"][()]), inertia=float(o["inertia"][()]),
            wrench=o["wrench"][()], gravity=o["gravity"][()],
            geometry=SimpleNamespace(points=c["sample_point"][()], normals=c["sample_normal"][()],
                                     curvature=c["curvature"][()]),
        )  # fmt: skip
        stored = {k: g[k][()] for k in ("D", "Kp", "Kd")}
        stored["f_n"], stored["f_t"] = c["f_n"][()], c["f_t"][()]
        topology = g.attrs["topology"]
    return point, SimpleNamespace(describe=lambda: law), topology, stored


def test_demo_design_read_back_from_hdf5_matches_the_reference(demo_file):
    """The stored D, Kp, Kd and forces, and the model rebuilt from the file, against the reference.

    The design is an equilibrium by the reference: object and chain residual
    below 1e-8 of the largest contact force.
    """
    import gripper_topologies
    from codesign.app import stored as app_stored

    point, law, topology, stored = _read_design(demo_file, "design0")
    ref = Reference(gripper_topologies.load(topology), law)
    want = ref.linearize(point)
    for name in ("D", "Kp", "Kd"):
        assert rel_error(stored[name], getattr(want, name)) < TOL, name
    forces = ref.contact_forces(point.q, point)
    np.testing.assert_allclose(stored["f_n"], forces[:, 0], rtol=TOL)
    np.testing.assert_allclose(stored["f_t"], forces[:, 1], rtol=TOL, atol=TOL * forces.max())
    np.testing.assert_allclose(want.residual, 0.0, atol=TOL * forces.max())
    model, rebuilt, _shape = app_stored.design_point(demo_file, "design0", check=False)
    lin = model.linearize(rebuilt)
    for name in ("D", "Kp", "Kd"):
        assert rel_error(getattr(lin, name), getattr(want, name)) < TOL, name


# ---------------------------------------------------------------------------
# the stability criterion
# ---------------------------------------------------------------------------


def test_stability_criterion_equals_the_reference_criterion():
    """α, β, γ, δ and the margin 1 − (γ² + βγδ)/(αβ²) of docs/theory/stability.rst, computed by
    sqrtm.

    Random SPD D and random Kp, Kd with skew parts from 0 to comparable with the
    symmetric ones, so every term of the margin matters; and the model's
    linearisations at reference equilibria of every topology.
    """
    rng = np.random.default_rng(3)
    systems = []
    for n in (2, 3, 5):
        for skew in (0.0, 0.05, 0.3, 1.0):
            A = rng.standard_normal((n, n))
            D = A @ A.T + n * np.eye(n)
            B, C = rng.standard_normal((n, n)), rng.standard_normal((n, n))
            Kp = 10 * (B @ B.T + n * np.eye(n)) + skew * 10 * (C - C.T)
            Kd = B.T @ B + np.eye(n) + skew * (B - B.T)
            systems.append((D, Kp, Kd))
    for name in TOPOLOGIES:
        _model, ref, points = _equilibria(name, "rubber", count=1, seed=2)
        lin = ref.linearize(points[0])
        systems.append((lin.D, lin.Kp, lin.Kd))
    margins = []
    for D, Kp, Kd in systems:
        got, want = project_criterion(D, Kp, Kd), criterion(D, Kp, Kd)
        for name in ("alpha", "beta", "gamma", "delta"):
            scale = max(abs(want.alpha), abs(want.gamma)) if name in ("alpha", "gamma") else max(
                abs(want.beta), abs(want.delta))  # fmt: skip
            np.testing.assert_allclose(getattr(got, name), getattr(want, name), atol=1e-10 * scale)
        if np.isfinite(want.margin):
            np.testing.assert_allclose(got.margin, want.margin, rtol=1e-8, atol=1e-10)
            margins.append(want.margin)
        else:
            assert got.margin == -np.inf
        assert bool(got.certified) == want.certified
    # both verdicts, and certified systems whose skew parts matter
    assert min(margins) < 0 and any(0 < m < 0.99 for m in margins)
