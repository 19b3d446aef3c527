"""A two-finger pincer: one revolute finger on each side of a palm (an example topology).

Each finger is a single link hinged on the palm and pointing up; a circular pad
sits near its tip, on the side that faces the object. The hinge positions,
the finger length and where the pad sits along the finger are design dimensions.

Conventions this module shows (see the "Your own gripper topology" tutorial):

* a chain starts at its base pose (``base_x``, ``base_y`` [m], ``base_angle``
  [rad] from the world x-axis); joint i is followed by link i, and a revolute
  joint turns everything after it by ``q + offset`` [rad] counter-clockwise;
* a pad's centre is ``along`` the link from the link's start and ``across`` it,
  **positive to the left of the link's direction** [m];
* ``q_nominal`` is the configuration the solver starts from.
"""

from __future__ import annotations

import math

from codesign.kinematics import Chain, Dimension, Joint, Link, Pad, Topology


def build(*, pad_radius: float = 0.01, torque_limit: float = 5.0) -> Topology:
    """Build the pincer.

    Parameters
    ----------
    pad_radius : float
        Radius of both pads [m].
    torque_limit : float
        Actuator limit of each finger joint [N·m].

    Returns
    -------
    Topology
        Two chains of one revolute joint each (n_g = 2), k = 2 pads, dimensions
        ``left_x, right_x, finger_length, pad_along``.
    """
    dimensions = (  # name, nominal, lower, upper [m]
        Dimension("left_x", -0.06, -0.10, -0.03, doc="left hinge x"),
        Dimension("right_x", 0.06, 0.03, 0.10, doc="right hinge x"),
        Dimension("finger_length", 0.12, 0.06, 0.20, doc="finger length"),
        Dimension("pad_along", 0.10, 0.03, 0.20, doc="pad centre along the finger"),
    )
    limits = (-math.radians(60), math.radians(60))  # [rad] each finger from vertical

    def finger(side: str, sign: float) -> Chain:
        # Both fingers point up (base_angle = +90°). "Left of the link direction" is then
        # -x: the right finger's object side, the left finger's outside. So the left pad
        # needs a negative `across`, the right one a positive one.
        return Chain(
            name=side,
            base_x=f"{side}_x",  # a dimension name: the hinge position is designed
            base_y=0.0,
            base_angle=math.pi / 2,
            joints=(Joint("revolute", *limits, torque_limit, name=f"{side}_hinge"),),
            links=(Link("finger_length", 0.3, name=f"{side}_finger"),),
            pads=(Pad(0, "pad_along", sign * pad_radius, pad_radius, 0.005, name=f"{side}_pad"),),
        )

    return Topology(
        name="pincer",
        chains=(finger("left", -1.0), finger("right", +1.0)),
        dimensions=dimensions,
        description="two 1R fingers on a palm, one pad each",
        q_nominal=(0.0, 0.0),
    )
