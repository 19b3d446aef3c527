"""Tests of gripper_topologies: every topology builds and loads; seed geometry; load errors."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from problems import pad_jacobians_by_central_differences

import gripper_topologies
from codesign.errors import TopologyError
from codesign.kinematics import J_HAT, Kinematics, Topology

EXPECTED = {  # name: (n_g, k)
    "fixture": (0, 2),
    "parallel_jaw": (2, 2),
    "three_finger": (6, 3),
    "two_finger_2r": (4, 2),
    "whole_arm_2r": (2, 2),
    "whole_arm_3r": (3, 3),
}

# the whole-arm paper §7: ellipse with semi-axes 120 and 80 mm, centre d* = (20, 170) mm, θ0* = 0
ELLIPSE_A, ELLIPSE_B, ELLIPSE_CENTRE = 0.12, 0.08, np.array([0.02, 0.17])


def _ellipse_points(n: int = 50_000) -> np.ndarray:
    t = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return ELLIPSE_CENTRE[:, None] + np.array([ELLIPSE_A * np.cos(t), ELLIPSE_B * np.sin(t)])


def _inside_ellipse(p: np.ndarray) -> np.ndarray:
    x, y = (p - ELLIPSE_CENTRE[:, None]) / np.array([[ELLIPSE_A], [ELLIPSE_B]])
    return x**2 + y**2 < 1.0


def test_available_lists_the_shipped_topologies():
    assert gripper_topologies.available() == tuple(sorted(EXPECTED))


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_every_topology_builds_loads_by_name_and_has_its_sizes(name):
    topology = gripper_topologies.load(name)
    assert isinstance(topology, Topology)
    assert topology.name == name
    assert (topology.n_joints, topology.n_pads) == EXPECTED[name]
    assert topology.S.shape == (topology.n_joints, topology.n_joints)
    assert np.all(topology.torque_limits > 0)
    kin = Kinematics(topology)
    assert kin.forward.size_out("pad_centres") == (2, topology.n_pads)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_nominal_pose_puts_distinct_pads_at_distinct_non_overlapping_places(name):
    pose = Kinematics(gripper_topologies.load(name)).pose()
    c, r = pose.pad_centres, pose.pad_radii
    for i in range(c.shape[1]):
        for j in range(i + 1, c.shape[1]):
            assert np.linalg.norm(c[:, i] - c[:, j]) > r[i] + r[j]


def test_default_skew_matrices_are_the_documented_ones():
    np.testing.assert_array_equal(gripper_topologies.load("parallel_jaw").S, J_HAT)
    np.testing.assert_array_equal(gripper_topologies.load("whole_arm_2r").S, J_HAT)
    S4 = gripper_topologies.load("two_finger_2r").S
    np.testing.assert_array_equal(S4, [[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, -1], [0, 0, 1, 0]])


def test_whole_arm_2r_at_seed_angles_touches_the_seed_ellipse_and_clears_it_with_links():
    topology = gripper_topologies.load("whole_arm_2r")
    np.testing.assert_allclose(np.degrees(topology.q_nominal), [2.6, 143.3], rtol=1e-12)
    pose = Kinematics(topology).pose()
    np.testing.assert_allclose(pose.joint_origins[:, 0], [0.0, 0.0], atol=0)  # joint 1 at origin
    boundary = _ellipse_points()
    for i in range(2):
        gap = np.min(np.linalg.norm(boundary - pose.pad_centres[:, [i]], axis=0))
        assert pose.pad_radii[i] - 0.5e-3 < gap < pose.pad_radii[i] + 0.5e-3  # touching
    s = np.linspace(0.0, 1.0, 2001)
    for i in range(2):  # the link bars do not cross the object
        seg = pose.link_start[:, [i]] + s * (pose.link_end[:, [i]] - pose.link_start[:, [i]])
        assert not np.any(_inside_ellipse(seg))


def test_whole_arm_2r_link1_shorter_than_045_m_would_let_link2_cut_the_ellipse():
    kin = Kinematics(gripper_topologies.load("whole_arm_2r"))
    pose = kin.pose(dims={"link1_length": 0.40})
    s = np.linspace(0.0, 1.0, 2001)
    seg = pose.link_start[:, [1]] + s * (pose.link_end[:, [1]] - pose.link_start[:, [1]])
    assert np.any(_inside_ellipse(seg))


def test_whole_arm_3r_nominal_pads_touch_the_ellipse_bottom_right_and_top():
    pose = Kinematics(gripper_topologies.load("whole_arm_3r")).pose()
    r = 0.03
    extremes = np.array([[0.02, 0.09], [0.14, 0.17], [0.02, 0.25]]).T  # bottom, right, top
    normals = np.array([[0.0, -1.0], [1.0, 0.0], [0.0, 1.0]]).T  # outward there
    np.testing.assert_allclose(pose.pad_centres, extremes + r * normals, atol=1e-12)


def test_two_finger_2r_mirrored_joint_angles_give_mirrored_pads():
    topology = gripper_topologies.load("two_finger_2r")
    kin = Kinematics(topology)
    sep = 0.14
    rng = np.random.default_rng(7)
    for _ in range(5):
        ql = rng.uniform(topology.joint_lower[:2], topology.joint_upper[:2])
        pose = kin.pose([*ql, *(-ql)], {"base_separation": sep})
        left, right = pose.pad_centres[:, 0], pose.pad_centres[:, 1]
        np.testing.assert_allclose([sep - left[0], left[1]], right, atol=1e-14)


def test_parallel_jaw_closing_both_fingers_narrows_the_gap_by_twice_the_travel():
    kin = Kinematics(gripper_topologies.load("parallel_jaw"))
    wide, narrow = kin.pose([0.05, 0.05]), kin.pose([0.03, 0.03])
    gap = [np.diff(p.pad_centres[0])[0] for p in (wide, narrow)]
    np.testing.assert_allclose(gap[0] - gap[1], 2 * 0.02, rtol=1e-12)


def _three_finger_closed_form(topology, q, d):
    """Fingertip centres (3, 2) and their Jacobians (3, 2, 2) of three planar 2R fingers."""
    dim = dict(zip(topology.dimension_names, d, strict=True))
    l1, l2 = dim["link1_length"], dim["link2_length"]
    tips, jacs = np.zeros((3, 2)), np.zeros((3, 2, 2))
    for i, angle in enumerate(np.radians([270.0, 30.0, 150.0])):
        a1 = angle + np.pi + q[2 * i]  # each base points at the centre
        a2 = a1 + q[2 * i + 1]
        u1, u2 = np.array([np.cos(a1), np.sin(a1)]), np.array([np.cos(a2), np.sin(a2)])
        base = np.array([dim[f"base{i + 1}_x"], dim[f"base{i + 1}_y"]])
        tips[i] = base + l1 * u1 + l2 * u2
        perp1, perp2 = np.array([-u1[1], u1[0]]), np.array([-u2[1], u2[0]])
        jacs[i] = np.column_stack([l1 * perp1 + l2 * perp2, l2 * perp2])
    return tips, jacs


def test_three_finger_pads_follow_the_2r_closed_form_and_their_jacobians_central_differences():
    topology = gripper_topologies.load("three_finger")
    kin = Kinematics(topology)
    rng = np.random.default_rng(3)
    for _ in range(4):
        q = rng.uniform(topology.joint_lower, topology.joint_upper)
        d = rng.uniform(topology.dimension_lower, topology.dimension_upper)
        tips, jacs = _three_finger_closed_form(topology, q, d)
        pose = kin.pose(q, d)
        np.testing.assert_allclose(pose.pad_centres.T, tips, atol=1e-15)
        np.testing.assert_allclose(pose.pad_radii, [d[2]] * 3, atol=0)
        J = pad_jacobians_by_central_differences(kin, q, d)  # (pad, xy, joint)
        for i in range(3):  # a fingertip moves with its own finger's joints only
            own = slice(2 * i, 2 * i + 2)
            np.testing.assert_allclose(J[i][:, own], jacs[i], atol=1e-9)
            np.testing.assert_allclose(np.delete(J[i], [2 * i, 2 * i + 1], axis=1), 0.0, atol=0)


def test_three_finger_nominal_bases_sit_120_degrees_apart_and_the_pads_84_mm_from_the_centre():
    topology = gripper_topologies.load("three_finger")
    pose = Kinematics(topology).pose()
    bases = pose.joint_origins[:, ::2]  # proximal joints
    np.testing.assert_allclose(np.linalg.norm(bases, axis=0), 0.2, rtol=1e-14)
    np.testing.assert_allclose(np.degrees(np.arctan2(bases[1], bases[0])) % 360, [270, 30, 150])
    reach = 2 * 0.09 * math.cos(math.radians(50))  # tip on each finger's centre line
    np.testing.assert_allclose(pose.pad_centres, bases * (1 - reach / 0.2), atol=1e-15)
    np.testing.assert_array_equal(topology.S, np.kron(np.eye(3), J_HAT))
    np.testing.assert_array_equal(topology.torque_limits, [15.0] * 6)
    with pytest.raises(TopologyError, match="base_radius must be > 0"):
        gripper_topologies.load("three_finger", base_radius=-0.1)


def test_fixture_pads_sit_at_their_dimensions():
    topology = gripper_topologies.load("fixture", k=3, pad_radius=0.02)
    assert topology.dimension_names == ("pad1_x", "pad1_y", "pad2_x", "pad2_y", "pad3_x", "pad3_y")
    d = topology.dimension_vector(pad2_x=0.07, pad2_y=-0.01)
    pose = Kinematics(topology).pose(dims=d)
    np.testing.assert_allclose(pose.pad_centres, d.reshape(3, 2).T, atol=0)
    np.testing.assert_allclose(pose.pad_radii, [0.02] * 3)
    np.testing.assert_allclose(topology.dimension_nominal[:2], [-0.05, 0.0], atol=1e-15)
    with pytest.raises(TopologyError, match="k must be an int >= 1, got 0"):
        gripper_topologies.load("fixture", k=0)


def test_topology_options_change_the_description():
    topology = gripper_topologies.load("whole_arm_2r", torque_limit=5.0, pad_radius=0.02)
    np.testing.assert_array_equal(topology.torque_limits, [5.0, 5.0])
    assert [p.radius for p in topology.pads] == [0.02, 0.02]
    np.testing.assert_allclose(np.degrees(topology.joint_upper), [180.0, 170.0])


# ---- load(): user files and errors ----

USER_MODULE = '''
"""A user's one-joint topology."""
from codesign.kinematics import Chain, Dimension, Joint, Link, Pad, Topology


def build(length=0.1):
    return Topology(
        name="user_1r",
        chains=(Chain("arm", 0.0, 0.0, 0.0, (Joint("revolute", -1.0, 1.0, 2.0),),
                      (Link("arm_length", 0.5),), (Pad(0, "arm_length", 0.0, 0.01),)),),
        dimensions=(Dimension("arm_length", length, 0.05, 0.3),),
    )
'''


def test_load_accepts_a_path_to_a_user_module(tmp_path):
    path = tmp_path / "my_gripper.py"
    path.write_text(USER_MODULE)
    for arg in (str(path), path):
        topology = gripper_topologies.load(arg, length=0.2)
        assert topology.name == "user_1r"
        pose = Kinematics(topology).pose([math.pi / 2])
        np.testing.assert_allclose(pose.pad_centres[:, 0], [0.0, 0.2], atol=1e-15)


def test_load_rejects_an_unknown_name_listing_the_available_ones():
    with pytest.raises(TopologyError, match=r"unknown topology 'no_such'.*'whole_arm_2r'"):
        gripper_topologies.load("no_such")


def test_load_rejects_a_module_without_build_naming_the_file(tmp_path):
    path = tmp_path / "nobuild.py"
    path.write_text("x = 1\n")
    with pytest.raises(TopologyError, match=r"nobuild\.py' does not define a function build"):
        gripper_topologies.load(path)


def test_load_rejects_build_returning_something_else(tmp_path):
    path = tmp_path / "returns_dict.py"
    path.write_text("def build():\n    return {'links': []}\n")
    with pytest.raises(TopologyError, match=r"returns_dict\.py'.*must return .*Topology, got dict"):
        gripper_topologies.load(path)


def test_load_rejects_missing_files_broken_files_and_unknown_options(tmp_path):
    with pytest.raises(TopologyError, match=r"absent\.py' does not exist"):
        gripper_topologies.load(tmp_path / "absent.py")
    broken = tmp_path / "broken.py"
    broken.write_text("def build(:\n")
    with pytest.raises(TopologyError, match=r"broken\.py' failed to import: SyntaxError"):
        gripper_topologies.load(broken)
    with pytest.raises(TopologyError, match=r"does not accept options \{'colour': 'red'\}"):
        gripper_topologies.load("parallel_jaw", colour="red")
    with pytest.raises(TopologyError, match="must be a topology name or a path, got 3"):
        gripper_topologies.load(3)


def test_package_topology_files_load_by_path_too():
    path = Path(gripper_topologies.__file__).with_name("parallel_jaw.py")
    assert gripper_topologies.load(path).n_joints == 2
