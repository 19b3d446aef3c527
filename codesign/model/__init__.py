"""The grasp system model: object, gripper and compliant contacts together.

docs/theory/model.rst and docs/theory/dynamics.rst. The object B (pose
``q0 = (dx, dy, θ)``) is held by the pads of a
gripper topology (joints ``q_g``) through compliant frictional contacts. This
module assembles the generalised force

.. math:: Q(q, q'; θ) = \\sum_i Q_i(q, q') + Q_{ext} + [0; τ_{ctrl}] + Q_{gravity}

as CasADi expressions, once per (topology, contact law, controller), and
linearises it by automatic differentiation at an equilibrium:
``Kp = −∂Q/∂q``, ``Kd = −∂Q/∂q'``, ``A = [[0, I], [−D⁻¹Kp, −D⁻¹Kd]]``.

Everything that varies between grasps — dimensions, gains, the equilibrium
(``q*``, loading slopes ``c``, feed-forward ``τ*``), the contact geometry on the
object, the loads and the object's mass — is an *input* of the named CasADi
Functions, so the same Functions serve numeric evaluation and NLPs. The contact
law (material) is fixed per model.

Tangential displacement (docs/theory/model.rst): ``δt_i(q) = c_i δn_i* + t_i*ᵀ[(Y_i(q) −
Y_i(q*)) − (X_i(q) − X_i(q*))]`` with ``X_i`` the object-fixed material point at
the object's end of the overlap ``x_i(q*)`` and ``Y_i`` the pad-fixed material
point at the pad's end ``y_i(q*)``; with this choice ``Kp`` is exactly symmetric
for ``c = 0`` and a conservative law.

The package: the records (:mod:`~codesign.model._records`), the contact
kinematics (:mod:`~codesign.model._contacts`) and the generalised forces
(:mod:`~codesign.model._forces`) that the model and the nonlinear simulator
(:class:`codesign.stability.Simulator`) share, the controller and its gain-name
grammar (:mod:`~codesign.model._controller`), and :class:`GraspModel`
(:mod:`~codesign.model._grasp`).

Import convention::

    import codesign as cds
    model = cds.model.GraspModel(topology, law)
"""

from __future__ import annotations

from codesign.model._contacts import (
    ContactKinematics,
    contact_kinematics,
    place_object_contacts,
    walton_displacement,
)
from codesign.model._controller import (
    CONTROLLER_STRUCTURES,
    Controller,
    GainKind,
    is_antisymmetric,
    is_derivative,
)
from codesign.model._forces import applied_force, contact_generalized_force, grasp_symbols
from codesign.model._grasp import GraspModel
from codesign.model._records import (
    ContactGeometry,
    ContactState,
    Equilibrium,
    GraspPoint,
    Linearization,
)

__all__ = [
    "CONTROLLER_STRUCTURES",
    "ContactGeometry",
    "ContactKinematics",
    "ContactState",
    "Controller",
    "Equilibrium",
    "GainKind",
    "GraspModel",
    "GraspPoint",
    "Linearization",
    "applied_force",
    "contact_generalized_force",
    "contact_kinematics",
    "grasp_symbols",
    "is_antisymmetric",
    "is_derivative",
    "place_object_contacts",
    "walton_displacement",
]
