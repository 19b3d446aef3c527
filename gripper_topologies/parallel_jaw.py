"""Parallel-jaw gripper: two prismatic fingers with circular tips (2 DoF).

A palm at (palm_x, palm_y) carries two fingers that slide horizontally towards
each other. Each finger is a vertical bar of length ``finger_length`` pointing
up from the palm, with a circular pad of radius ``tip_radius`` centred at its
tip. The joint variable of each finger is its distance from the palm's centre
line [m], positive outwards (left finger at palm_x − q1, right at palm_x + q2),
so closing the jaw decreases both.

Defaults (options of :func:`build`): 0.5 kg/m aluminium bar fingers, 0.02 kg
pads, 50 N per finger, travel 0–0.1 m. S = Ĵ.

Import convention::

    import codesign as cds
    import gripper_topologies

    topology = gripper_topologies.load("parallel_jaw")
"""

from __future__ import annotations

import math

from codesign.kinematics import Chain, Dimension, Joint, Link, Pad, Topology

__all__ = ["build"]


def build(
    *,
    linear_density: float = 0.5,  # [kg/m], 20 x 10 mm aluminium bar
    pad_mass: float = 0.02,  # [kg] per tip pad
    force_limit: float = 50.0,  # [N] per finger actuator
    travel: float = 0.1,  # [m], largest distance of a finger from the centre line
) -> Topology:
    """Build the parallel-jaw gripper.

    Parameters
    ----------
    linear_density : float
        Mass per length of the finger bars [kg/m].
    pad_mass : float
        Mass of each tip pad [kg].
    force_limit : float
        Actuator force limit of each finger [N].
    travel : float
        Upper joint limit: a finger's largest distance from the palm centre
        line [m] (lower limit 0).

    Returns
    -------
    Topology
        n_g = 2 (left, right opening), k = 2, dimensions
        ``palm_x, palm_y, finger_length, tip_radius``.
    """
    palm_x = 0.0  # nominal [m], palm centre, design variable
    palm_y = 0.0  # nominal [m], design variable
    finger_length = 0.08  # nominal [m], design variable
    tip_radius = 0.01  # nominal [m], design variable
    dimensions = (
        Dimension("palm_x", palm_x, -0.2, 0.2, doc="palm centre x"),
        Dimension("palm_y", palm_y, -0.2, 0.2, doc="palm centre y"),
        Dimension("finger_length", finger_length, 0.03, 0.15, doc="finger length"),
        Dimension("tip_radius", tip_radius, 0.003, 0.03, doc="tip pad radius"),
    )

    def finger(name: str, outwards: float) -> Chain:
        # the chain frame points up (base angle 90°); the slide direction is
        # `outwards` relative to it: +90° → world −x (left), −90° → world +x (right)
        return Chain(
            name=name,
            base_x="palm_x",
            base_y="palm_y",
            base_angle=math.pi / 2,  # [rad]
            joints=(Joint("prismatic", 0.0, travel, force_limit, axis_angle=outwards, name=name),),
            links=(Link("finger_length", linear_density, name=f"{name}_finger"),),
            pads=(Pad(0, "finger_length", 0.0, "tip_radius", pad_mass, name=f"{name}_tip"),),
        )

    return Topology(
        name="parallel_jaw",
        chains=(finger("left", math.pi / 2), finger("right", -math.pi / 2)),
        dimensions=dimensions,
        description="parallel-jaw gripper, two prismatic fingers with circular tips",
        q_nominal=(0.04, 0.04),  # [m], jaw open 80 mm between finger axes
    )
