"""Whole-arm grasp with a two-link finger (the whole-arm paper §7, the elliptic example).

A planar 2R "finger" encircles the object: joint 1 at the base (the world
origin at nominal dimensions), joint 2 relative to link 1, one 30 mm circular
pad on each link. With the nominal dimensions the paper's equilibrium angles
q1* = 2.6°, q2* = 143.3° put both pads in touch (gap < 0.3 mm) with the paper's
ellipse (semi-axes 120 × 80 mm, centre d* = (20, 170) mm, θ0* = 0): pad 1 under
the object, pad 2 on its upper right.

Pads sit on the links' inner side (positive ``across``, to the left of the link
direction, i.e. towards the object when the finger closes counter-clockwise).
Pad 2 lies on link 2's inner face (across = pad radius). Link 1 passes 89 mm
below the ellipse at q1* = 2.6°, so pad 1 sits on a 29 mm standoff
(across = 59 mm). Link 1 must be ≳ 0.45 m for link 2 to clear the object; the
nominal 0.513 m makes pad 2 touch.

Defaults (options of :func:`build`): 20 × 10 mm aluminium bar links,
0.5 kg/m; pads 0.02 kg; 20 N·m per joint; q1 ∈ [−π, π], q2 ∈ [−170°, 170°].

Import convention::

    import codesign as cds
    import gripper_topologies

    topology = gripper_topologies.load("whole_arm_2r")
"""

from __future__ import annotations

import math

from codesign.kinematics import Chain, Dimension, Joint, Link, Pad, Topology

__all__ = ["build"]


def build(
    *,
    pad_radius: float = 0.03,  # [m], the whole-arm paper: "contacts have 30 mm radius"
    pad1_across: float = 0.059,  # [m], pad 1 centre to the inner side of link 1 (standoff)
    pad2_across: float = 0.03,  # [m], pad 2 on link 2's inner face (= pad radius)
    linear_density: float = 0.5,  # [kg/m], 20 x 10 mm aluminium bar
    pad_mass: float = 0.02,  # [kg] per pad
    torque_limit: float = 20.0,  # [N m] per joint
) -> Topology:
    """Build the 2R whole-arm finger with one pad per link.

    Parameters
    ----------
    pad_radius : float
        Radius of both pads [m] (fixed, not a design variable).
    pad1_across, pad2_across : float
        Fixed perpendicular offsets of the pad centres from the link axes,
        positive towards the inner (left) side [m].
    linear_density : float
        Mass per length of both links [kg/m].
    pad_mass : float
        Mass of each pad [kg].
    torque_limit : float
        Actuator torque limit of each joint [N·m].

    Returns
    -------
    Topology
        n_g = 2, k = 2, dimensions ``link1_length, link2_length, pad1_along,
        pad2_along, base_x, base_y``; S = Ĵ; q_nominal = (2.6°, 143.3°).
    """
    link1_length = 0.513  # nominal [m], design variable
    link2_length = 0.50  # nominal [m], design variable
    pad1_along = 0.032  # nominal [m] from joint 1 along link 1, design variable
    pad2_along = 0.45  # nominal [m] from joint 2 along link 2, design variable
    base_x = 0.0  # nominal [m], position of joint 1, design variable
    base_y = 0.0  # nominal [m], design variable
    dimensions = (
        Dimension("link1_length", link1_length, 0.1, 0.8, doc="link 1 length"),
        Dimension("link2_length", link2_length, 0.1, 0.8, doc="link 2 length"),
        Dimension("pad1_along", pad1_along, 0.0, 0.8, doc="pad 1 centre along link 1"),
        Dimension("pad2_along", pad2_along, 0.0, 0.8, doc="pad 2 centre along link 2"),
        Dimension("base_x", base_x, -0.3, 0.3, doc="joint 1 position x"),
        Dimension("base_y", base_y, -0.3, 0.3, doc="joint 1 position y"),
    )
    finger = Chain(
        name="finger",
        base_x="base_x",
        base_y="base_y",
        base_angle=0.0,  # [rad], q1 measured from the world x-axis
        joints=(
            Joint("revolute", -math.pi, math.pi, torque_limit, name="shoulder"),
            Joint("revolute", math.radians(-170), math.radians(170), torque_limit, name="elbow"),
        ),
        links=(
            Link("link1_length", linear_density, name="link1"),
            Link("link2_length", linear_density, name="link2"),
        ),
        pads=(
            Pad(0, "pad1_along", pad1_across, pad_radius, pad_mass, name="pad1"),
            Pad(1, "pad2_along", pad2_across, pad_radius, pad_mass, name="pad2"),
        ),
    )
    return Topology(
        name="whole_arm_2r",
        chains=(finger,),
        dimensions=dimensions,
        description="2R whole-arm finger, one 30 mm pad per link (the whole-arm paper §7)",
        q_nominal=(math.radians(2.6), math.radians(143.3)),  # [rad], the whole-arm paper's q*
    )
