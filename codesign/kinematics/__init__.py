"""Planar kinematic chains whose design dimensions are CasADi symbols.

A gripper *topology* is a frozen description — serial chains of revolute and
prismatic joints, uniform-bar links and circular contact pads — in which every
geometric quantity is either a number or the name of a design
:class:`Dimension`. :class:`Kinematics` turns a topology into named CasADi
Functions of the joint vector ``q_g`` and the dimension vector ``dims`` (pad
centres, pad frames, the mass matrix ``D_g``, gravity and joint torques), built
once and evaluated numerically or called on symbols inside an NLP (docs/theory/
§§1, 4, 5).

Conventions
-----------
- Each chain starts at its base pose ``(base_x, base_y, base_angle)``; the
  *chain frame* has its origin at the current point and its x-axis along the
  current direction ``phi``.
- Joint ``i`` acts first, then link ``i`` follows it. A revolute joint rotates
  the frame by ``q + offset``; a prismatic joint translates it by
  ``q + offset`` along the unit axis at angle ``phi + axis_angle``.
- Link ``i`` is a bar from the frame origin along the frame x-axis; the next
  joint sits at its end. Pads on link ``i`` are fixed to that frame at the link
  start: ``centre = start + R(phi) (along, across)`` with ``across`` positive to
  the left of the link direction. Pads with ``link = -1`` are fixed to the base.
- All units are SI: [m], [rad], [kg], [N], [N·m].

Import convention::

    import codesign as cds
    from codesign.kinematics import Kinematics, Topology
"""

from __future__ import annotations

from codesign.kinematics._forward import Kinematics, Pose, build_kinematics
from codesign.kinematics._topology import (
    J_HAT,
    JOINT_KINDS,
    Chain,
    Dimension,
    Joint,
    Link,
    Pad,
    Topology,
    default_skew,
)

__all__ = [
    "JOINT_KINDS",
    "J_HAT",
    "Chain",
    "Dimension",
    "Joint",
    "Kinematics",
    "Link",
    "Pad",
    "Pose",
    "Topology",
    "build_kinematics",
    "default_skew",
]
