"""Fixture: k stationary circular pads (the natural-compliance and multi-contact papers), n_g = 0.

The pad centres are the design dimensions ``pad{i}_x, pad{i}_y`` [m]
(i = 1 … k) in the world frame; the pads do not move, so the grasp is a
fixture ("stationary fingers") and the gripper contributes no coordinates.
The natural-compliance paper's two-finger example uses fingers of 1 cm radius, the default here.
Nominal centres are spread on a circle of radius ``spread`` around the origin,
pad 1 on the left (at 180°), then counter-clockwise.

Import convention::

    import codesign as cds
    import gripper_topologies

    topology = gripper_topologies.load("fixture", k=3)
"""

from __future__ import annotations

import math

from codesign.errors import TopologyError
from codesign.kinematics import Chain, Dimension, Pad, Topology

__all__ = ["build"]


def build(
    *,
    k: int = 2,  # number of pads
    pad_radius: float = 0.01,  # [m], the natural-compliance paper: "fingers radii are 1 cm"
    spread: float = 0.05,  # [m], radius of the circle of nominal pad centres
    bound: float = 0.2,  # [m], |pad{i}_x|, |pad{i}_y| <= bound
) -> Topology:
    """Build a fixture of ``k`` stationary pads.

    Parameters
    ----------
    k : int
        Number of pads, >= 1.
    pad_radius : float
        Radius of every pad [m] (fixed).
    spread : float
        Distance of the nominal pad centres from the origin [m].
    bound : float
        Bound on each centre coordinate [m].

    Returns
    -------
    Topology
        n_g = 0, k pads, dimensions ``pad1_x, pad1_y, …, padk_x, padk_y``.

    Raises
    ------
    TopologyError
        If k is not an int >= 1.
    """
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise TopologyError(f"fixture: k must be an int >= 1, got {k!r}")
    dimensions = []
    pads = []
    for i in range(1, k + 1):
        angle = math.pi + 2.0 * math.pi * (i - 1) / k  # [rad], nominal direction
        x = spread * math.cos(angle)  # nominal [m], design variable
        y = spread * math.sin(angle)  # nominal [m], design variable
        dimensions += [
            Dimension(f"pad{i}_x", x, -bound, bound, doc=f"pad {i} centre x"),
            Dimension(f"pad{i}_y", y, -bound, bound, doc=f"pad {i} centre y"),
        ]
        pads.append(Pad(-1, f"pad{i}_x", f"pad{i}_y", pad_radius, name=f"pad{i}"))
    base = Chain(
        name="fixture", base_x=0.0, base_y=0.0, base_angle=0.0, joints=(), links=(), pads=pads
    )
    return Topology(
        name="fixture",
        chains=(base,),
        dimensions=tuple(dimensions),
        description=f"fixture of {k} stationary pads of {pad_radius} m radius",
    )
