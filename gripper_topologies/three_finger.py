"""Three independent 2R fingers around the object, 120° apart (6 DoF, k = 3).

A planar analogue of Riedel et al.'s (2010) PARAGRIP (three arms holding one object): the
finger bases sit on a circle of radius ``base_radius`` around the gripper's
centre (the world origin at nominal dimensions), at 270° (below), 30° (upper
right) and 150° (upper left). Each finger's base frame points at that centre
(base angle = its position angle + 180°), so at q = (0, 0) a finger is
stretched straight towards the centre. Joint 2 is relative to link 1, angles
counter-clockwise positive. Each fingertip carries a circular pad centred at the
tip of link 2.

The three fingers share their link lengths and pad radius (identical fingers);
each base position is its own pair of dimensions (``base<i>_x``, ``base<i>_y``,
nominal on the circle, free within ±0.15 m of it) so that a study may move a
base. The base directions stay fixed.

The nominal pose bends every finger by (+50°, −100°): the tip stays on the
finger's centre line, 2·0.09·cos 50° = 116 mm in from its base, so with the
nominal 0.09 m links and 0.2 m base circle the pad centres are 84 mm from the
centre (finger 1's pad, 10 mm, then touches the bottom of a 150 mm square
centred there).

Defaults (options of :func:`build`): 0.5 kg/m aluminium bar links, 0.02 kg
pads, 15 N·m per joint (Riedel et al. (2010), Table 1's "maximal drive torque"), proximal
joints within ±120°, distal within ±150°. S = blkdiag(Ĵ, Ĵ, Ĵ) (one Ĵ per finger).

Import convention::

    import codesign as cds
    import gripper_topologies

    topology = gripper_topologies.load("three_finger")
"""

from __future__ import annotations

import math

from codesign.errors import TopologyError
from codesign.kinematics import Chain, Dimension, Joint, Link, Pad, Topology

__all__ = ["BASE_ANGLES", "build"]

BASE_ANGLES = (270.0, 30.0, 150.0)
"""Position angles of the finger bases on their circle, fingers 1, 2, 3 [deg]."""


def build(
    *,
    base_radius: float = 0.2,  # [m], nominal distance of each base from the centre
    linear_density: float = 0.5,  # [kg/m], 20 x 10 mm aluminium bar
    pad_mass: float = 0.02,  # [kg] per fingertip pad
    torque_limit: float = 15.0,  # [N m] per joint, Riedel et al. (2010) Table 1
) -> Topology:
    """Build the three-finger 2R gripper.

    Parameters
    ----------
    base_radius : float
        Radius of the circle the nominal finger bases sit on [m], > 0.
    linear_density : float
        Mass per length of the links [kg/m].
    pad_mass : float
        Mass of each fingertip pad [kg].
    torque_limit : float
        Actuator torque limit of each joint [N·m].

    Returns
    -------
    Topology
        n_g = 6 (finger 1 q1, q2, finger 2 q1, q2, finger 3 q1, q2), k = 3,
        dimensions ``link1_length, link2_length, tip_radius, base1_x, base1_y,
        base2_x, base2_y, base3_x, base3_y``.

    Raises
    ------
    TopologyError
        ``base_radius`` is not a positive number.
    """
    if isinstance(base_radius, bool) or not isinstance(base_radius, int | float):
        raise TopologyError(f"three_finger: base_radius must be a number [m], got {base_radius!r}")
    if not (math.isfinite(base_radius) and base_radius > 0):
        raise TopologyError(f"three_finger: base_radius must be > 0 [m], got {base_radius!r}")
    link1_length = 0.09  # nominal [m], all fingers, design variable
    link2_length = 0.09  # nominal [m], all fingers, design variable
    tip_radius = 0.01  # nominal [m], fingertip pad radius, design variable
    dimensions = [
        Dimension("link1_length", link1_length, 0.03, 0.2, doc="proximal link length"),
        Dimension("link2_length", link2_length, 0.03, 0.2, doc="distal link length"),
        Dimension("tip_radius", tip_radius, 0.003, 0.03, doc="fingertip pad radius"),
    ]
    proximal = (math.radians(-120), math.radians(120))  # [rad], from the base direction
    distal = (math.radians(-150), math.radians(150))  # [rad], relative to link 1
    travel = 0.15  # [m], how far a base may move from its nominal place (each axis)

    chains = []
    for i, angle in enumerate(BASE_ANGLES, start=1):
        a = math.radians(angle)
        name = f"finger{i}"
        for axis, nominal in (("x", base_radius * math.cos(a)), ("y", base_radius * math.sin(a))):
            nominal = round(nominal, 15) + 0.0  # cos(270°) is -1.8e-16, not 0
            dimensions.append(Dimension(f"base{i}_{axis}", nominal, nominal - travel,
                                        nominal + travel, doc=f"{name} base {axis}"))  # fmt: skip
        chains.append(
            Chain(
                name=name,
                base_x=f"base{i}_x",
                base_y=f"base{i}_y",
                base_angle=a + math.pi,  # [rad], pointing at the centre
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
        )
    bend = (math.radians(50), math.radians(-100))  # [rad], tip on the finger's centre line
    return Topology(
        name="three_finger",
        chains=tuple(chains),
        dimensions=tuple(dimensions),
        description="three 2R fingers with fingertip pads, bases 120° apart around the object",
        q_nominal=bend * 3,
    )
