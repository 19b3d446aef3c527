"""Tests of codesign.kinematics against closed forms, trigonometry and finite differences."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest
from problems import pad_jacobians_by_central_differences

import gripper_topologies
from codesign.errors import TopologyError
from codesign.kinematics import (
    Chain,
    Dimension,
    Joint,
    Kinematics,
    Link,
    Pad,
    Topology,
    build_kinematics,
    default_skew,
)

TOPOLOGIES = gripper_topologies.available()
RNG_SEED = 20240601


def _kin(name: str, **options) -> Kinematics:
    return Kinematics(gripper_topologies.load(name, **options))


def _random_state(topology: Topology, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    q = rng.uniform(topology.joint_lower, topology.joint_upper)
    d = rng.uniform(topology.dimension_lower, topology.dimension_upper)
    return q, d


def _num(x) -> np.ndarray:
    return np.array(x, dtype=float)


def _value(topology: Topology, dims: np.ndarray, v: float | str) -> float:
    """Resolve a float-or-dimension-name by hand (independent of Kinematics)."""
    if isinstance(v, str):
        return float(dims[list(topology.dimension_names).index(v)])
    return float(v)


def _rot(a: float) -> np.ndarray:
    return np.array([[math.cos(a), -math.sin(a)], [math.sin(a), math.cos(a)]])


def _cross(a: np.ndarray, b: np.ndarray) -> float:
    return float(a[0] * b[1] - a[1] * b[0])


def _mixed_chain() -> Topology:
    """Prismatic slide (tilted base, axis at 30° to the frame, offset) then a revolute joint."""
    return Topology(
        name="mixed",
        chains=(
            Chain(
                name="arm",
                base_x="bx",
                base_y=0.1,
                base_angle="beta",
                joints=(
                    Joint("prismatic", -0.2, 0.2, 40.0, axis_angle=math.pi / 6, offset=0.02),
                    Joint("revolute", -3.0, 3.0, 5.0, offset=0.3),
                ),
                links=(Link("l1", 0.8), Link(0.15, 0.4)),
                pads=(
                    Pad(0, 0.05, "c1", 0.01, 0.05),
                    Pad(1, "a2", -0.02, "r2", 0.03),
                    Pad(-1, 0.01, 0.02, 0.005),
                ),
            ),
        ),
        dimensions=(
            Dimension("bx", 0.05, -1.0, 1.0),
            Dimension("beta", 0.4, -3.0, 3.0, unit="rad"),
            Dimension("l1", 0.2, 0.05, 0.5),
            Dimension("c1", 0.01, -0.05, 0.05),
            Dimension("a2", 0.1, 0.0, 0.2),
            Dimension("r2", 0.02, 0.005, 0.04),
        ),
    )


# ---- forward kinematics ----


def test_forward_kinematics_of_2r_chain_matches_hand_trigonometry():
    kin = _kin("whole_arm_2r")
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED)
    across1, across2 = t.pads[0].across, t.pads[1].across
    for _ in range(10):
        q, d = _random_state(t, rng)
        dd = dict(zip(t.dimension_names, d, strict=True))
        q1, q12 = q[0], q[0] + q[1]
        u1, n1 = np.array([math.cos(q1), math.sin(q1)]), np.array([-math.sin(q1), math.cos(q1)])
        u2, n2 = np.array([math.cos(q12), math.sin(q12)]), np.array([-math.sin(q12), math.cos(q12)])
        base = np.array([dd["base_x"], dd["base_y"]])
        elbow = base + dd["link1_length"] * u1
        tip = elbow + dd["link2_length"] * u2
        pad1 = base + dd["pad1_along"] * u1 + across1 * n1
        pad2 = elbow + dd["pad2_along"] * u2 + across2 * n2
        out = kin.forward(q_g=q, dims=d)
        np.testing.assert_allclose(_num(out["pad_centres"]), np.c_[pad1, pad2], atol=1e-14)
        np.testing.assert_allclose(_num(out["pad_radii"]), [[0.03, 0.03]], atol=1e-15)
        np.testing.assert_allclose(_num(out["joint_origins"]), np.c_[base, elbow], atol=1e-14)
        np.testing.assert_allclose(_num(out["joint_axes"]), np.c_[u1, u2], atol=1e-14)
        np.testing.assert_allclose(_num(out["link_start"]), np.c_[base, elbow], atol=1e-14)
        np.testing.assert_allclose(_num(out["link_end"]), np.c_[elbow, tip], atol=1e-14)
        np.testing.assert_allclose(
            _num(out["link_com"]), np.c_[(base + elbow) / 2, (elbow + tip) / 2], atol=1e-14
        )


def test_forward_kinematics_of_parallel_jaw_moves_tips_horizontally():
    kin = _kin("parallel_jaw")
    d = kin.topology.dimension_vector(palm_x=0.03, palm_y=-0.02, finger_length=0.09)
    out = kin.forward(q_g=[0.025, 0.06], dims=d)
    np.testing.assert_allclose(
        _num(out["pad_centres"]), [[0.03 - 0.025, 0.03 + 0.06], [0.07, 0.07]], atol=1e-15
    )
    np.testing.assert_allclose(_num(out["joint_axes"]), [[-1.0, 1.0], [0.0, 0.0]], atol=1e-15)


def test_forward_kinematics_of_prismatic_then_revolute_chain_matches_hand_geometry():
    kin = Kinematics(_mixed_chain())
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED + 1)
    for _ in range(10):
        q, d = _random_state(t, rng)
        bx, beta, l1, c1, a2, r2 = d
        base = np.array([bx, 0.1])
        axis = np.array([math.cos(beta + math.pi / 6), math.sin(beta + math.pi / 6)])
        start1 = base + (q[0] + 0.02) * axis
        u1 = np.array([math.cos(beta), math.sin(beta)])
        elbow = start1 + l1 * u1
        phi2 = beta + q[1] + 0.3
        u2 = np.array([math.cos(phi2), math.sin(phi2)])
        pads = np.c_[
            start1 + _rot(beta) @ [0.05, c1],
            elbow + _rot(phi2) @ [a2, -0.02],
            base + _rot(beta) @ [0.01, 0.02],
        ]
        out = kin.forward(q_g=q, dims=d)
        np.testing.assert_allclose(_num(out["pad_centres"]), pads, atol=1e-14)
        np.testing.assert_allclose(_num(out["pad_radii"]), [[0.01, r2, 0.005]], atol=1e-15)
        np.testing.assert_allclose(_num(out["joint_origins"]), np.c_[base, elbow], atol=1e-14)
        np.testing.assert_allclose(_num(out["joint_axes"]), np.c_[axis, u2], atol=1e-14)
        np.testing.assert_allclose(
            _num(out["link_end"]), np.c_[elbow, elbow + 0.15 * u2], atol=1e-14
        )
        frame = kin.pad_frame(q_g=q, dims=d)
        np.testing.assert_allclose(_num(frame["origin"]), np.c_[start1, elbow, base], atol=1e-14)
        np.testing.assert_allclose(_num(frame["angle"]), [[beta, phi2, beta]], atol=1e-14)


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_pad_frame_is_consistent_with_pad_centres(name):
    kin = _kin(name)
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED + 2)
    for _ in range(5):
        q, d = _random_state(t, rng)
        centres = _num(kin.forward(q_g=q, dims=d)["pad_centres"])
        frame = kin.pad_frame(q_g=q, dims=d)
        origin, angle = _num(frame["origin"]), _num(frame["angle"]).reshape(-1)
        for i, pad in enumerate(t.pads):
            local = [_value(t, d, pad.along), _value(t, d, pad.across)]
            np.testing.assert_allclose(
                centres[:, i], origin[:, i] + _rot(angle[i]) @ local, atol=1e-14
            )


# ---- dynamics ----


def test_mass_matrix_of_2r_chain_matches_textbook_closed_form():
    rho = 0.7  # [kg/m]
    kin = _kin("whole_arm_2r", pad_mass=0.0, linear_density=rho)
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED + 3)
    for _ in range(10):
        q, d = _random_state(t, rng)
        l1, l2 = d[t.dimension_index("link1_length")], d[t.dimension_index("link2_length")]
        m1, m2, lc1, lc2 = rho * l1, rho * l2, l1 / 2, l2 / 2
        I1, I2 = m1 * l1**2 / 12, m2 * l2**2 / 12
        c2 = math.cos(q[1])
        D11 = m1 * lc1**2 + I1 + m2 * (l1**2 + lc2**2 + 2 * l1 * lc2 * c2) + I2
        D12 = m2 * (lc2**2 + l1 * lc2 * c2) + I2
        D22 = m2 * lc2**2 + I2
        np.testing.assert_allclose(
            _num(kin.mass_matrix(q, d)), [[D11, D12], [D12, D22]], rtol=1e-12, atol=1e-15
        )


def test_mass_matrix_counts_pad_point_mass_and_disk_inertia():
    # one revolute joint, massless link, one pad of mass m, radius r at distance a:
    # D = m a^2 + m r^2 / 2 (parallel-axis theorem)
    m, r, a, c = 0.3, 0.02, 0.12, 0.04
    t = Topology(
        name="one_pad",
        chains=(
            Chain(
                "c",
                0.0,
                0.0,
                0.0,
                (Joint("revolute", -1, 1, 1),),
                (Link(0.2, 0.0),),
                (Pad(0, a, c, r, m),),
            ),
        ),
        dimensions=(),
    )
    D = _num(Kinematics(t).mass_matrix([0.3], []))
    np.testing.assert_allclose(D, [[m * (a**2 + c**2) + 0.5 * m * r**2]], rtol=1e-14)


@pytest.mark.parametrize("name", TOPOLOGIES)
def test_mass_matrix_is_symmetric_positive_definite_at_random_states(name):
    kin = _kin(name)
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED + 4)
    for _ in range(10):
        q, d = _random_state(t, rng)
        D = _num(kin.mass_matrix(q_g=q, dims=d)["D_g"]).reshape(t.n_joints, t.n_joints)
        np.testing.assert_allclose(D, D.T, atol=1e-16)
        if t.n_joints:
            assert np.linalg.eigvalsh(D).min() > 0.0


def _potential(kin: Kinematics, q: np.ndarray, d: np.ndarray, g: np.ndarray) -> float:
    """V = −Σ m_b gᵀ com_b, masses taken from the description by hand."""
    t = kin.topology
    out = kin.forward(q_g=q, dims=d)
    com, centres = _num(out["link_com"]), _num(out["pad_centres"])
    V = 0.0
    for i, link in enumerate(t.links):
        V -= link.linear_density * _value(t, d, link.length) * g @ com[:, i]
    for i, pad in enumerate(t.pads):
        if pad.link >= 0:
            V -= pad.mass * g @ centres[:, i]
    return V


@pytest.mark.parametrize("name", [*TOPOLOGIES, "mixed"])
def test_gravity_force_equals_minus_gradient_of_potential_by_central_differences(name):
    kin = Kinematics(_mixed_chain()) if name == "mixed" else _kin(name)
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED + 5)
    h = 1e-6
    for _ in range(3):
        q, d = _random_state(t, rng)
        g = rng.normal(size=2) * 9.81
        ref = np.zeros(t.n_joints)
        for j in range(t.n_joints):
            e = np.zeros(t.n_joints)
            e[j] = h
            ref[j] = -(_potential(kin, q + e, d, g) - _potential(kin, q - e, d, g)) / (2 * h)
        tau = _num(kin.gravity_force(q_g=q, dims=d, gravity=g)["tau_g"]).reshape(-1)
        np.testing.assert_allclose(tau, ref, rtol=1e-6, atol=1e-9)


def test_gravity_force_of_2r_chain_matches_textbook_closed_form():
    rho, g = 0.5, 9.81
    kin = _kin("whole_arm_2r", pad_mass=0.0, linear_density=rho)
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED + 6)
    q, d = _random_state(t, rng)
    l1, l2 = d[t.dimension_index("link1_length")], d[t.dimension_index("link2_length")]
    m1, m2 = rho * l1, rho * l2
    tau1 = -g * ((m1 * l1 / 2 + m2 * l1) * math.cos(q[0]) + m2 * l2 / 2 * math.cos(q[0] + q[1]))
    tau2 = -g * m2 * l2 / 2 * math.cos(q[0] + q[1])
    tau = _num(kin.gravity_force(q, d, [0.0, -g])).reshape(-1)
    np.testing.assert_allclose(tau, [tau1, tau2], rtol=1e-12)


# ---- joint torques ----


@pytest.mark.parametrize("name", [*TOPOLOGIES, "mixed"])
def test_joint_torque_equals_jacobian_transpose_force_by_central_differences(name):
    kin = Kinematics(_mixed_chain()) if name == "mixed" else _kin(name)
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED + 7)
    for _ in range(3):
        q, d = _random_state(t, rng)
        F = rng.normal(size=(2, t.n_pads)) * 10.0
        J = pad_jacobians_by_central_differences(kin, q, d)
        ref = sum(J[i].T @ F[:, i] for i in range(t.n_pads))
        tau = _num(kin.joint_torque(q_g=q, dims=d, forces=F)["tau"]).reshape(-1)
        np.testing.assert_allclose(tau, ref, rtol=1e-7, atol=1e-8)


@pytest.mark.parametrize("name", [*TOPOLOGIES, "mixed"])
def test_joint_torque_is_moment_about_revolute_joints_and_axial_force_on_prismatic(name):
    # docs/theory/dynamics.rst: revolute (p − o_j) × F, prismatic a_jᵀF, for every joint j that
    # moves the pad
    kin = Kinematics(_mixed_chain()) if name == "mixed" else _kin(name)
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED + 8)
    q, d = _random_state(t, rng)
    F = rng.normal(size=(2, t.n_pads))
    out = kin.forward(q_g=q, dims=d)
    p, o, a = (_num(out[n]) for n in ("pad_centres", "joint_origins", "joint_axes"))
    ref = np.zeros(t.n_joints)
    j0 = i = 0
    for chain in t.chains:
        for pad in chain.pads:
            for local in range(pad.link + 1):  # joints 0 … pad.link of this chain move it
                j = j0 + local
                if chain.joints[local].kind == "revolute":
                    ref[j] += _cross(p[:, i] - o[:, j], F[:, i])
                else:
                    ref[j] += a[:, j] @ F[:, i]
            i += 1
        j0 += len(chain.joints)
    tau = _num(kin.joint_torque(q, d, F)).reshape(-1)
    np.testing.assert_allclose(tau, ref, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name", ["whole_arm_3r", "mixed"])
def test_wrench_torque_equals_force_at_pad_fixed_point_by_central_differences(name):
    kin = Kinematics(_mixed_chain()) if name == "mixed" else _kin(name)
    t = kin.topology
    rng = np.random.default_rng(RNG_SEED + 9)
    q, d = _random_state(t, rng)
    F = rng.normal(size=(2, t.n_pads))
    w = rng.normal(size=(2, t.n_pads)) * 0.03  # offset of the loaded point from the centre

    def points(qq):  # pad-fixed material points y = c + w at q, followed to qq
        c0 = _num(kin.forward(q_g=q, dims=d)["pad_centres"])
        fr0, fr = kin.pad_frame(q_g=q, dims=d), kin.pad_frame(q_g=qq, dims=d)
        o0, a0 = _num(fr0["origin"]), _num(fr0["angle"]).reshape(-1)
        o, a = _num(fr["origin"]), _num(fr["angle"]).reshape(-1)
        y0 = c0 + w
        return np.stack(
            [o[:, i] + _rot(a[i]) @ _rot(a0[i]).T @ (y0[:, i] - o0[:, i]) for i in range(t.n_pads)]
        )

    h = 1e-6
    ref = np.zeros(t.n_joints)
    for j in range(t.n_joints):
        e = np.zeros(t.n_joints)
        e[j] = h
        dy = (points(q + e) - points(q - e)) / (2 * h)  # (k, 2)
        ref[j] = sum(dy[i] @ F[:, i] for i in range(t.n_pads))
    M = np.array([[_cross(w[:, i], F[:, i]) for i in range(t.n_pads)]])
    tau = _num(kin.wrench_torque(q_g=q, dims=d, forces=F, moments=M)["tau"]).reshape(-1)
    np.testing.assert_allclose(tau, ref, rtol=1e-7, atol=1e-9)


# ---- fixtures (n_g = 0) ----


def test_fixture_kinematics_has_zero_sized_joint_quantities():
    kin = _kin("fixture", k=3)
    t = kin.topology
    d = np.arange(1.0, 7.0) / 100
    out = kin.forward(q_g=np.zeros(0), dims=d)
    np.testing.assert_allclose(_num(out["pad_centres"]), d.reshape(3, 2).T, atol=0)
    assert _num(out["joint_origins"]).shape in {(2, 0), (0,)}
    assert kin.mass_matrix(np.zeros(0), d).shape == (0, 0)
    assert kin.gravity_force(np.zeros(0), d, [0, -9.81]).shape == (0, 1)
    assert kin.joint_torque(np.zeros(0), d, np.ones((2, 3))).shape == (0, 1)
    assert t.S.shape == (0, 0)
    assert kin.pose(dims=d).joint_origins.shape == (2, 0)


# ---- the description's API and validation ----


def test_functions_have_documented_names_and_io():
    kin = _kin("whole_arm_2r")
    expected = {
        "forward": (
            ["q_g", "dims"],
            [
                "pad_centres",
                "pad_radii",
                "joint_origins",
                "joint_axes",
                "link_start",
                "link_end",
                "link_com",
            ],
        ),
        "pad_frame": (["q_g", "dims"], ["origin", "angle"]),
        "mass_matrix": (["q_g", "dims"], ["D_g"]),
        "gravity_force": (["q_g", "dims", "gravity"], ["tau_g"]),
        "joint_torque": (["q_g", "dims", "forces"], ["tau"]),
        "wrench_torque": (["q_g", "dims", "forces", "moments"], ["tau"]),
    }
    for attr, (ins, outs) in expected.items():
        f = getattr(kin, attr)
        assert (f.name(), f.name_in(), f.name_out()) == (attr, ins, outs)
    assert kin.forward.size_in("dims") == (6, 1)
    assert kin.joint_torque.size_in("forces") == (2, 2)


def test_default_skew_is_block_diagonal_j_hat():
    np.testing.assert_array_equal(
        default_skew(3), [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    )
    assert default_skew(0).shape == (0, 0)


def test_dimension_vector_overrides_by_name():
    t = gripper_topologies.load("parallel_jaw")
    v = t.dimension_vector(tip_radius=0.02)
    assert v[t.dimension_index("tip_radius")] == 0.02
    assert v[t.dimension_index("finger_length")] == t.dimension("finger_length").nominal
    with pytest.raises(TopologyError, match="unknown dimension 'nope'"):
        t.dimension_vector(nope=1.0)


def test_kinematics_survives_pickling():
    kin = _kin("two_finger_2r")
    clone = pickle.loads(pickle.dumps(kin))
    q, d = kin.topology.q_nominal, kin.topology.dimension_nominal
    np.testing.assert_array_equal(_num(clone.mass_matrix(q, d)), _num(kin.mass_matrix(q, d)))
    assert build_kinematics(kin.topology).topology is kin.topology


def _one_link(link=None, pad=None, joint=None, dims=None, S=None, **chain):
    """A 1R topology whose parts can be replaced to provoke errors."""
    kw = {
        "name": "c",
        "base_x": 0.0,
        "base_y": 0.0,
        "base_angle": 0.0,
        "joints": (joint or Joint("revolute", -1.0, 1.0, 1.0),),
        "links": (link or Link("len", 0.5),),
        "pads": (pad or Pad(0, 0.1, 0.0, 0.01),),
    }
    kw.update(chain)
    dims = (Dimension("len", 0.2, 0.1, 0.3),) if dims is None else dims
    return Topology(name="t", chains=(Chain(**kw),), dimensions=dims, S=S)


@pytest.mark.parametrize(
    ("make", "match"),
    [
        (lambda: Link(-0.1, 0.5), r"length must be > 0 \[m\], got -0.1"),
        (lambda: Link(0.0, 0.5), r"length must be > 0 \[m\], got 0.0"),
        (lambda: Link(0.1, -1.0), r"linear_density must be >= 0 \[kg/m\], got -1.0"),
        (lambda: Pad(0, 0.1, 0.0, 0.0), r"radius must be > 0 \[m\], got 0.0"),
        (lambda: Pad(0, 0.1, 0.0, -0.01), r"radius must be > 0 \[m\], got -0.01"),
        (lambda: Pad(-2, 0.1, 0.0, 0.01), r"link must be >= -1 .*got -2"),
        (lambda: Pad(0, 0.1, 0.0, 0.01, mass=-1.0), r"mass must be >= 0 \[kg\], got -1.0"),
        (lambda: Joint("revolute", 1.0, -1.0, 5.0), r"limits reversed, lower=1.0 > upper=-1.0"),
        (lambda: Joint("helical", -1.0, 1.0, 5.0), r"kind must be one of .*got 'helical'"),
        (lambda: Joint("revolute", -1.0, 1.0, 0.0), r"torque_limit must be > 0 .*got 0.0"),
        (lambda: Joint("revolute", float("nan"), 1.0, 1.0), r"lower must be finite, got nan"),
        (lambda: Dimension("w", 0.5, 0.6, 0.4), r"'w': lower must be <= upper"),
        (lambda: Dimension("w", 0.7, 0.1, 0.4), r"'w': nominal must lie in .*got 0.7"),
        (lambda: Dimension("2w", 0.1, 0.0, 1.0), r"name must be an identifier, got '2w'"),
        (lambda: _one_link(link=Link("missing_len", 0.5)), r"links\[0\].length .*'missing_len'"),
        (lambda: _one_link(pad=Pad(0, "pad_a", 0.0, 0.01)), r"pads\[0\].along .*'pad_a'"),
        (lambda: _one_link(base_x="bx"), r"chain 'c' base_x refers to unknown dimension 'bx'"),
        (lambda: _one_link(pad=Pad(0, 0.1, 0.0, "len2")), r"pads\[0\].radius .*'len2'"),
        (
            lambda: _one_link(dims=(Dimension("len", 0.2, 0.0, 0.3),)),
            r"links\[0\].length uses dimension 'len' whose lower bound 0.0 is not > 0",
        ),
        (
            lambda: _one_link(dims=(Dimension("len", 0.2, 0.1, 0.3),) * 2),
            r"duplicate dimension names \['len'\]",
        ),
        (lambda: _one_link(pad=Pad(1, 0.1, 0.0, 0.01)), r"pads\[0\].link = 1 but the chain"),
        (lambda: _one_link(links=()), r"one link per joint, got 1 joints and 0 links"),
        (lambda: _one_link(pads=()), r"needs at least one pad"),
        (lambda: _one_link(S=[[1.0]]), r"S must be skew-symmetric"),
        (lambda: _one_link(S=np.zeros((2, 2))), r"S must be 1x1 \(n_g = 1\), got shape \(2, 2\)"),
    ],
)
def test_bad_descriptions_raise_topology_error_naming_the_field(make, match):
    with pytest.raises(TopologyError, match=match):
        make()


def test_q_nominal_outside_joint_limits_is_rejected():
    good = _one_link()
    with pytest.raises(TopologyError, match=r"q_nominal \[2.0\] outside the joint limits"):
        Topology(name="t", chains=good.chains, dimensions=good.dimensions, q_nominal=[2.0])


def test_numeric_helpers_reject_wrong_sizes():
    kin = _kin("whole_arm_2r")
    with pytest.raises(TopologyError, match="q_g must be 2 finite values"):
        kin.pose(q_g=[0.1])
    with pytest.raises(TopologyError, match="dims must be 6 finite values"):
        kin.pose(dims=[0.1, 0.2])
    pose = kin.pose(dims={"link1_length": 0.6})
    np.testing.assert_allclose(np.hypot(*pose.link_end[:, 0]), 0.6, rtol=1e-14)
