"""Whole-arm grasp with a three-link finger, one pad per link (k = 3).

A planar 3R finger wraps an object from below, the right and above: at the
nominal dimensions and q_nominal = (0°, 90°, 90°) its base is at (0, 0.03) m and
its three 30 mm pads touch the bottom, right and top extreme points of seed
000's ellipse (semi-axes 120 × 80 mm, centre (20, 170) mm, axes along x, y).
Pads sit on the links' inner faces (across = pad radius, to the left of each
link, towards the object when the finger closes counter-clockwise).

Defaults (options of :func:`build`): 0.5 kg/m aluminium bar links, 0.02 kg pads,
20 N·m per joint; q1 ∈ [−π, π], q2, q3 ∈ [−170°, 170°] relative.
S = blkdiag(Ĵ, 0) (the default: one Ĵ for joints 1–2, none for joint 3).

Import convention::

    import codesign as cds
    import gripper_topologies

    topology = gripper_topologies.load("whole_arm_3r")
"""

from __future__ import annotations

import math

from codesign.kinematics import Chain, Dimension, Joint, Link, Pad, Topology

__all__ = ["build"]


def build(
    *,
    pad_radius: float = 0.03,  # [m], as the whole-arm paper's pads
    linear_density: float = 0.5,  # [kg/m], 20 x 10 mm aluminium bar
    pad_mass: float = 0.02,  # [kg] per pad
    torque_limit: float = 20.0,  # [N m] per joint
) -> Topology:
    """Build the 3R whole-arm finger with one pad per link.

    Parameters
    ----------
    pad_radius : float
        Radius of the three pads [m] (fixed); also their across offset.
    linear_density : float
        Mass per length of the links [kg/m].
    pad_mass : float
        Mass of each pad [kg].
    torque_limit : float
        Actuator torque limit of each joint [N·m].

    Returns
    -------
    Topology
        n_g = 3, k = 3, dimensions ``link{1,2,3}_length, pad{1,2,3}_along,
        base_x, base_y``.
    """
    link1_length = 0.20  # nominal [m], design variable
    link2_length = 0.28  # nominal [m], design variable
    link3_length = 0.25  # nominal [m], design variable
    pad1_along = 0.02  # nominal [m] along link 1, design variable
    pad2_along = 0.14  # nominal [m] along link 2, design variable
    pad3_along = 0.18  # nominal [m] along link 3, design variable
    base_x = 0.0  # nominal [m], joint 1 position, design variable
    base_y = 0.03  # nominal [m], design variable
    dimensions = (
        Dimension("link1_length", link1_length, 0.05, 0.6, doc="link 1 length"),
        Dimension("link2_length", link2_length, 0.05, 0.6, doc="link 2 length"),
        Dimension("link3_length", link3_length, 0.05, 0.6, doc="link 3 length"),
        Dimension("pad1_along", pad1_along, 0.0, 0.6, doc="pad 1 centre along link 1"),
        Dimension("pad2_along", pad2_along, 0.0, 0.6, doc="pad 2 centre along link 2"),
        Dimension("pad3_along", pad3_along, 0.0, 0.6, doc="pad 3 centre along link 3"),
        Dimension("base_x", base_x, -0.3, 0.3, doc="joint 1 position x"),
        Dimension("base_y", base_y, -0.3, 0.3, doc="joint 1 position y"),
    )
    relative = (math.radians(-170), math.radians(170))  # [rad], joints 2 and 3
    finger = Chain(
        name="finger",
        base_x="base_x",
        base_y="base_y",
        base_angle=0.0,  # [rad]
        joints=(
            Joint("revolute", -math.pi, math.pi, torque_limit, name="joint1"),
            Joint("revolute", *relative, torque_limit, name="joint2"),
            Joint("revolute", *relative, torque_limit, name="joint3"),
        ),
        links=tuple(Link(f"link{i}_length", linear_density, name=f"link{i}") for i in (1, 2, 3)),
        pads=tuple(
            Pad(i - 1, f"pad{i}_along", pad_radius, pad_radius, pad_mass, name=f"pad{i}")
            for i in (1, 2, 3)
        ),
    )
    return Topology(
        name="whole_arm_3r",
        chains=(finger,),
        dimensions=dimensions,
        description="3R whole-arm finger, one pad per link",
        q_nominal=(0.0, math.pi / 2, math.pi / 2),  # [rad]
    )
