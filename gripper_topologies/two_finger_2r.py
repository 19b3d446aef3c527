"""Two 2R fingers with fingertip pads (4 DoF), a symmetric design.

The left finger's base is at the origin, the right finger's at
(base_separation, 0); both point up (base angle 90°). The two fingers share
their link lengths (one ``link1_length``, one ``link2_length``: a mirror-symmetric
design), and each fingertip carries a circular pad centred at the tip of link
2. Joint angles are counter-clockwise positive, so a mirror-symmetric pose has
q_right = −q_left; the nominal pose (left −10°, −20°; right +10°, +20°) curls
both fingers inwards with the tips 49 mm apart (centre to centre).

Defaults (options of :func:`build`): 0.5 kg/m aluminium bar links, 0.02 kg
pads, 2 N·m per joint, joints within ±90° (proximal) and ±150° (distal).
S = blkdiag(Ĵ, Ĵ) (one Ĵ per finger).

Import convention::

    import codesign as cds
    import gripper_topologies

    topology = gripper_topologies.load("two_finger_2r")
"""

from __future__ import annotations

import math

from codesign.kinematics import Chain, Dimension, Joint, Link, Pad, Topology

__all__ = ["build"]


def build(
    *,
    linear_density: float = 0.5,  # [kg/m], 20 x 10 mm aluminium bar
    pad_mass: float = 0.02,  # [kg] per fingertip pad
    torque_limit: float = 2.0,  # [N m] per joint
) -> Topology:
    """Build the symmetric two-finger 2R gripper.

    Parameters
    ----------
    linear_density : float
        Mass per length of the links [kg/m].
    pad_mass : float
        Mass of each fingertip pad [kg].
    torque_limit : float
        Actuator torque limit of each joint [N·m].

    Returns
    -------
    Topology
        n_g = 4 (left q1, q2, right q1, q2), k = 2, dimensions
        ``link1_length, link2_length, tip_radius, base_separation``.
    """
    link1_length = 0.06  # nominal [m], both fingers, design variable
    link2_length = 0.05  # nominal [m], both fingers, design variable
    tip_radius = 0.01  # nominal [m], fingertip pad radius, design variable
    base_separation = 0.12  # nominal [m], distance between the finger bases, design variable
    dimensions = (
        Dimension("link1_length", link1_length, 0.02, 0.15, doc="proximal link length"),
        Dimension("link2_length", link2_length, 0.02, 0.15, doc="distal link length"),
        Dimension("tip_radius", tip_radius, 0.003, 0.03, doc="fingertip pad radius"),
        Dimension("base_separation", base_separation, 0.04, 0.25, doc="base distance"),
    )
    proximal = (-math.pi / 2, math.pi / 2)  # [rad]
    distal = (math.radians(-150), math.radians(150))  # [rad], relative to link 1

    def finger(name: str, base_x: float | str) -> Chain:
        return Chain(
            name=name,
            base_x=base_x,
            base_y=0.0,  # [m]
            base_angle=math.pi / 2,  # [rad], pointing up
            joints=(
                Joint("revolute", *proximal, torque_limit, name=f"{name}_proximal"),
                Joint("revolute", *distal, torque_limit, name=f"{name}_distal"),
            ),
            links=(
                Link("link1_length", linear_density, name=f"{name}_link1"),
                Link("link2_length", linear_density, name=f"{name}_link2"),
            ),
            pads=(Pad(1, "link2_length", 0.0, "tip_radius", pad_mass, name=f"{name}_tip"),),
        )

    q_left = (math.radians(-10), math.radians(-20))  # [rad], nominal left finger
    return Topology(
        name="two_finger_2r",
        chains=(finger("left", 0.0), finger("right", "base_separation")),
        dimensions=dimensions,
        description="two symmetric 2R fingers with fingertip pads",
        q_nominal=(*q_left, -q_left[0], -q_left[1]),
    )
