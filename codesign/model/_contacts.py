"""Contact kinematics of a grasp (private; re-exported by :mod:`codesign.model`).

docs/theory/model.rst: the overlaps ``δn_i``, contact normals and overlap end points of
the pads on the object at a configuration ``q``, the Walton tangential
displacement ``δt_i(q)`` along the linear loading path to ``q*``, and the
inverse pad placement (the contact geometry that puts the object's contacts
under the pads). One copy, used by :class:`~codesign.model.GraspModel` and by
the nonlinear simulator :class:`codesign.stability.Simulator`.

Import convention::

    from codesign.model import contact_kinematics, walton_displacement
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from codesign._util import perp, rotation, rotation_sx
from codesign.contact import effective_radius_from_curvature
from codesign.model._records import ContactGeometry

__all__ = ["ContactKinematics", "contact_kinematics", "place_object_contacts",
           "walton_displacement"]  # fmt: skip


@dataclass(frozen=True)
class ContactKinematics:
    """Symbolic contact kinematics at one configuration (CasADi SX, world frame).

    Attributes
    ----------
    dn : casadi.SX (k,)
        Normal overlaps [m].
    normals : casadi.SX (2, k)
        Unit normals n_i from the pad centre into the object.
    object_points : casadi.SX (2, k)
        Overlap end points x_i(q) on the object [m].
    pad_points : casadi.SX (2, k)
        Overlap end points y_i(q) on the pads [m].
    pad_jacobians : tuple of casadi.SX
        k × (2, n_g): Jacobian of the pad-fixed material point now at y_i.
    radii : casadi.SX (k,)
        Effective radii R_i [m].
    """

    dn: ca.SX
    normals: ca.SX
    object_points: ca.SX
    pad_points: ca.SX
    pad_jacobians: tuple
    radii: ca.SX


def contact_kinematics(kinematics, q, dims, points, normals, curvature) -> ContactKinematics:
    """Symbolic overlaps, normals and overlap end points at configuration ``q``.

    The tangential displacement is path dependent; see :func:`walton_displacement`.

    Parameters
    ----------
    kinematics : codesign.kinematics.Kinematics
        The gripper's kinematics.
    q : casadi.SX (n,)
        Configuration ``(dx, dy, θ, q_g)``.
    dims : casadi.SX (n_dims,)
        Design dimensions [m].
    points, normals : casadi.SX (2, k)
        Contact points and outward unit normals on the object (body frame).
    curvature : casadi.SX (k,)
        Object curvature at the contacts [1/m].
    """
    k = kinematics.topology.n_pads
    fk = kinematics.forward(q_g=q[3:], dims=dims)
    frame = kinematics.pad_frame(q_g=q[3:], dims=dims)
    centres, radii = fk["pad_centres"], fk["pad_radii"]
    d, rot = q[:2], rotation_sx(q[2])
    dn, nrm, xs, ys, jacs, reff = [], [], [], [], [], []
    for i in range(k):
        p = d + rot @ points[:, i]  # contact point, world
        nu = rot @ normals[:, i]  # outward normal, world
        kappa, r = curvature[i], radii[i]
        y_cc = centres[:, i]
        gap = y_cc - p
        h = ca.dot(nu, gap)
        u = nu + kappa * gap
        norm_u = ca.sqrt(ca.dot(u, u))
        # overlap ρ + r − |x_cc − y_cc| written smoothly in κ = 1/ρ (κ = 0: flat)
        dn_i = r - (2 * h + kappa * ca.dot(gap, gap)) / (1 + norm_u)
        n_i = -u / norm_u  # from pad centre into the object
        # object end of the overlap x_i = x_cc − ρ n_i, smooth in κ
        x_i = p - (nu * (2 * h + kappa * ca.dot(gap, gap)) / (norm_u + 1) - gap) / norm_u
        y_i = y_cc + r * n_i
        # Jacobian of the pad-fixed material point currently at y_i
        o, phi = frame["origin"][:, i], frame["angle"][i]
        j_o = ca.jacobian(o, q)[:, 3:]
        j_phi = ca.jacobian(phi, q)[:, 3:]
        jacs.append(j_o + ca.mtimes(perp(y_i - o), j_phi))
        dn.append(dn_i)
        nrm.append(n_i)
        xs.append(x_i)
        ys.append(y_i)
        reff.append(effective_radius_from_curvature(kappa, r))
    return ContactKinematics(
        dn=ca.vertcat(*dn),
        normals=ca.horzcat(*nrm) if nrm else ca.SX(2, 0),
        object_points=ca.horzcat(*xs) if xs else ca.SX(2, 0),
        pad_points=ca.horzcat(*ys) if ys else ca.SX(2, 0),
        pad_jacobians=tuple(jacs),
        radii=ca.vertcat(*reff),
    )


def walton_displacement(kinematics, q, q_star, dims, slopes, geo_star: ContactKinematics):
    """``δt_i(q)`` of docs/theory/model.rst (linear loading to ``q*``, then material points).

    ``δt_i(q) = c_i δn_i* + t_i*ᵀ[(Y_i(q) − Y_i(q*)) − (X_i(q) − X_i(q*))]`` with
    ``X_i`` the object-fixed material point at ``x_i(q*)`` and ``Y_i`` the
    pad-fixed one at ``y_i(q*)``.

    Parameters
    ----------
    kinematics : codesign.kinematics.Kinematics
    q, q_star : casadi.SX (n,)
        Configuration and equilibrium configuration.
    dims : casadi.SX (n_dims,)
        Design dimensions [m].
    slopes : casadi.SX (k,)
        Walton loading slopes ``c_i`` [-].
    geo_star : ContactKinematics
        The contact kinematics at ``q_star``.
    """
    k = kinematics.topology.n_pads
    frame_now = kinematics.pad_frame(q_g=q[3:], dims=dims)
    frame_star = kinematics.pad_frame(q_g=q_star[3:], dims=dims)
    rot_rel = rotation_sx(q[2] - q_star[2])
    dts = []
    for i in range(k):
        x_star = geo_star.object_points[:, i]
        y_star = geo_star.pad_points[:, i]
        t_star = perp(geo_star.normals[:, i])
        # object-fixed point that was at x_i(q*)
        x_mat = q[:2] + rot_rel @ (x_star - q_star[:2])
        # pad-fixed point that was at y_i(q*)
        o_now, o_star = frame_now["origin"][:, i], frame_star["origin"][:, i]
        phi_rel = frame_now["angle"][i] - frame_star["angle"][i]
        y_mat = o_now + rotation_sx(phi_rel) @ (y_star - o_star)
        dts.append(slopes[i] * geo_star.dn[i] + ca.dot(t_star, (y_mat - y_star) - (x_mat - x_star)))
    return ca.vertcat(*dts) if dts else ca.SX(0, 1)


def place_object_contacts(kinematics, q, dims, dn, normals_world, curvature) -> ContactGeometry:
    """Contact geometry that puts the object's contacts under the pads at ``q``.

    Inverse of the pad placement of docs/theory/model.rst: the contact point of pad i is
    ``p_i = y_cc,i − (r_i − δn_i) ν_i`` (world), expressed in the body frame of
    an object at pose ``q[:3]``.

    Parameters
    ----------
    kinematics : codesign.kinematics.Kinematics
    q : array_like (n,)
        Configuration.
    dims : array_like (n_dims,)
        Design dimensions [m].
    dn : array_like (k,)
        Desired overlaps [m].
    normals_world : array_like (k, 2)
        Outward object normals in the world.
    curvature : array_like (k,)
        Object curvature at the contacts [1/m].
    """
    k = kinematics.topology.n_pads
    q = np.asarray(q, dtype=float)
    fk = kinematics.forward(q_g=q[3:], dims=np.asarray(dims, dtype=float))
    centres = np.array(fk["pad_centres"]).reshape(2, k).T
    radii = np.array(fk["pad_radii"]).ravel()
    nu = np.asarray(normals_world, dtype=float).reshape(k, 2)
    nu = nu / np.linalg.norm(nu, axis=1, keepdims=True)
    p_world = centres - (radii - np.asarray(dn, dtype=float))[:, None] * nu
    rot = rotation(float(q[2]))  # body → world; rows of (x @ rot) are rotᵀ x
    return ContactGeometry(
        points=(p_world - q[:2]) @ rot,
        normals=nu @ rot,
        curvature=np.asarray(curvature, dtype=float),
    )
