"""Generalised forces of a grasp (private; re-exported by :mod:`codesign.model`).

docs/theory/model.rst and docs/theory/dynamics.rst: the model's symbols, the
generalised force ``Q_i`` of one
contact force on the object and the pad, and the applied generalised force of
the loads, gravity and the joint torques. One copy, assembled by
:class:`~codesign.model.GraspModel` (smooth contact law) and by the nonlinear
simulator :class:`codesign.stability.Simulator` (separation and slip switched).

Import convention::

    from codesign.model import applied_force, contact_generalized_force, grasp_symbols
"""

from __future__ import annotations

import casadi as ca

from codesign._util import cross, perp

__all__ = ["applied_force", "contact_generalized_force", "grasp_symbols"]


def grasp_symbols(model) -> dict:
    """The CasADi symbols of every input of a grasp model, by name.

    ``q``, ``qd``, ``q_star`` (n), ``dims`` (n_dims), ``gains`` (n_gains),
    ``slopes`` (k), ``tau_star`` (n_g), ``points``, ``normals`` (2 × k),
    ``curvature`` (k), ``wrench`` (3), ``gravity`` (2), ``mass``, ``inertia``.

    Parameters
    ----------
    model : GraspModel
    """
    n, k, nd = model.n, model.k, model.topology.n_dims
    return {
        "q": ca.SX.sym("q", n),
        "qd": ca.SX.sym("qd", n),
        "q_star": ca.SX.sym("q_star", n),
        "dims": ca.SX.sym("dims", nd),
        "gains": ca.SX.sym("gains", model.controller.n_gains),
        "slopes": ca.SX.sym("slopes", k),
        "tau_star": ca.SX.sym("tau_star", model.n_g),
        "points": ca.SX.sym("points", 2, k),
        "normals": ca.SX.sym("normals", 2, k),
        "curvature": ca.SX.sym("curvature", k),
        "wrench": ca.SX.sym("wrench", 3),
        "gravity": ca.SX.sym("gravity", 2),
        "mass": ca.SX.sym("mass"),
        "inertia": ca.SX.sym("inertia"),
    }


def contact_generalized_force(q, f_n, f_t, normal, object_point, pad_jacobian):
    """Force ``F_i`` of one contact on the object and its generalised force ``Q_i``.

    ``F_i = f_n n_i + f_t Ĵ n_i``; ``Q_i = (F_i, (x_i − d) × F_i, −J_iᵀ F_i)``
    (the pad feels ``−F_i`` at its material point ``y_i``).

    Parameters
    ----------
    q : casadi.SX (n,)
        Configuration.
    f_n, f_t : casadi.SX
        Normal and tangential force components [N].
    normal : casadi.SX (2,)
        Contact normal n_i into the object.
    object_point : casadi.SX (2,)
        Overlap end point x_i on the object [m].
    pad_jacobian : casadi.SX (2, n_g)
        Jacobian of the pad-fixed material point at y_i.

    Returns
    -------
    F : casadi.SX (2,)
        Contact force on the object [N].
    Q_i : casadi.SX (n,)
        Its generalised force [N, N·m, N·m or N].
    """
    F = f_n * normal + f_t * perp(normal)  # force on the object
    arm = object_point - q[:2]
    return F, ca.vertcat(F, cross(arm, F), -pad_jacobian.T @ F)


def applied_force(kinematics, q, dims, wrench, gravity, mass, joint_torque=None):
    """``Q_ext + Q_gravity + [0; τ]``: loads, weights and joint torques.

    Parameters
    ----------
    kinematics : codesign.kinematics.Kinematics
    q : casadi.SX (n,)
        Configuration.
    dims : casadi.SX (n_dims,)
        Design dimensions [m].
    wrench : casadi.SX (3,)
        External force [N] and moment [N·m] on the object.
    gravity : casadi.SX (2,)
        Gravitational acceleration [m/s²].
    mass : casadi.SX
        Object mass [kg].
    joint_torque : casadi.SX (n_g,), optional
        Joint torques (the controller's) [N·m or N]; None: none.
    """
    tau_g = kinematics.gravity_force(q_g=q[3:], dims=dims, gravity=gravity)["tau_g"]
    tau = tau_g if joint_torque is None else joint_torque + tau_g
    return ca.vertcat(wrench[:2] + mass * gravity, wrench[2], tau)
