"""The grasp system model: object, gripper and compliant contacts together.

The theory pages docs/theory/model.rst, contact.rst, dynamics.rst. The object B (pose
``q0 = (dx, dy, θ)``) is held by the pads of a gripper topology (joints ``q_g``) through compliant
frictional contacts. This module assembles the generalised force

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

Import convention::

    import codesign as cds
    model = cds.model.GraspModel(topology, law)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import casadi as ca
import numpy as np

from codesign._controller import (
    CONTROLLER_STRUCTURES,
    Controller,
    GainKind,
    is_antisymmetric,
    is_derivative,
)
from codesign._util import cross, perp, rotation_sx
from codesign.contact import ContactLaw, effective_radius_from_curvature
from codesign.errors import ModelError
from codesign.kinematics import Kinematics, Topology

__all__ = [
    "CONTROLLER_STRUCTURES",
    "ContactGeometry",
    "ContactState",
    "Controller",
    "Equilibrium",
    "GainKind",
    "GraspModel",
    "GraspPoint",
    "Linearization",
    "is_antisymmetric",
    "is_derivative",
]

_J = np.array([[0.0, -1.0], [1.0, 0.0]])  # Ĵ: rotation by +90°


# ---------------------------------------------------------------------------
# descriptions
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class ContactGeometry:
    """Contact points on the object, in the body frame (origin at the centre of mass).

    Parameters
    ----------
    points : ndarray, shape (k, 2)
        Nominal contact points ``p_i`` [m].
    normals : ndarray, shape (k, 2)
        Outward unit normals ``ν_i`` of the object at ``p_i``.
    curvature : ndarray, shape (k,)
        Curvature ``κ_i = 1/ρ_i`` [1/m] of the object at ``p_i``; 0 on a flat edge.
        Convex contact only: κ ≥ 0.
    """

    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray

    def __post_init__(self):
        points = np.array(self.points, dtype=float, ndmin=2)
        normals = np.array(self.normals, dtype=float, ndmin=2)
        curvature = np.array(self.curvature, dtype=float, ndmin=1)
        k = points.shape[0]
        if points.shape != (k, 2) or normals.shape != (k, 2) or curvature.shape != (k,):
            raise ModelError(
                "ContactGeometry: points and normals must be (k, 2) and curvature (k,), got "
                f"{points.shape}, {normals.shape}, {curvature.shape}"
            )
        if not (np.all(np.isfinite(points)) and np.all(np.isfinite(normals))):
            raise ModelError("ContactGeometry: points and normals must be finite")
        norms = np.linalg.norm(normals, axis=1)
        if np.any(np.abs(norms - 1.0) > 1e-9):
            raise ModelError(f"ContactGeometry: normals must be unit vectors, norms {norms}")
        if np.any(~np.isfinite(curvature)) or np.any(curvature < 0):
            raise ModelError(
                f"ContactGeometry: curvature must be finite and >= 0 [1/m], got {curvature}"
            )
        for name, value in (("points", points), ("normals", normals), ("curvature", curvature)):
            value.flags.writeable = False
            object.__setattr__(self, name, value)

    @property
    def k(self) -> int:
        """Number of contacts."""
        return self.points.shape[0]

    @classmethod
    def from_boundary(cls, boundary, indices, centroid=(0.0, 0.0)) -> ContactGeometry:
        """Contacts at the samples ``indices`` of a sampled boundary.

        Parameters
        ----------
        boundary : codesign.objects.Boundary
            Sampled boundary in the shape's frame.
        indices : sequence of int
            Which samples carry the contacts, in pad order.
        centroid : array_like, shape (2,)
            Centre of mass in the shape's frame [m]; points are shifted so the body
            frame's origin is the centre of mass.
        """
        idx = np.asarray(indices, dtype=int)
        kappa = np.asarray(boundary.curvature, dtype=float)[idx]
        if np.any(kappa < 0):
            raise ModelError(f"ContactGeometry: samples {idx[kappa < 0]} are concave")
        return cls(
            points=np.asarray(boundary.points, dtype=float)[idx] - np.asarray(centroid),
            normals=np.asarray(boundary.normals, dtype=float)[idx],
            curvature=kappa,
        )


@dataclass(frozen=True)
class GraspPoint:
    """Numeric values of every model input at one grasp.

    Parameters
    ----------
    q : ndarray, shape (n,)
        Equilibrium configuration ``q* = (dx, dy, θ, q_g)`` [m, m, rad, rad or m].
    dims : ndarray, shape (n_dims,)
        Design dimensions in the topology's order [m].
    gains : ndarray, shape (n_gains,)
        Controller gains (see :class:`Controller`).
    geometry : ContactGeometry
        Contact points on the object (body frame).
    slopes : ndarray, shape (k,)
        Walton loading slopes ``c_i = δt_i*/δn_i*`` [-].
    tau_star : ndarray, shape (n_g,) or None
        Feed-forward joint torques [N·m or N]; None = the value that balances the
        gripper at ``q*`` (see :meth:`GraspModel.equilibrium`).
    mass : float
        Object mass [kg].
    inertia : float
        Object inertia about its centre of mass [kg·m²].
    wrench : ndarray, shape (3,)
        External force [N] and moment [N·m] on the object.
    gravity : ndarray, shape (2,)
        Gravitational acceleration [m/s²] (zeros: no gravity).
    """

    q: np.ndarray
    dims: np.ndarray
    gains: np.ndarray
    geometry: ContactGeometry
    slopes: np.ndarray
    mass: float
    inertia: float
    tau_star: np.ndarray | None = None
    wrench: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self):
        for name in ("q", "dims", "gains", "slopes", "wrench", "gravity"):
            value = np.array(getattr(self, name), dtype=float, ndmin=1)
            if not np.all(np.isfinite(value)):
                raise ModelError(f"GraspPoint: {name} must be finite, got {value}")
            value.flags.writeable = False
            object.__setattr__(self, name, value)
        if self.tau_star is not None:
            tau = np.array(self.tau_star, dtype=float, ndmin=1)
            tau.flags.writeable = False
            object.__setattr__(self, "tau_star", tau)
        if not self.mass > 0:
            raise ModelError(f"GraspPoint: mass must be > 0 [kg], got {self.mass}")
        if not self.inertia > 0:
            raise ModelError(f"GraspPoint: inertia must be > 0 [kg m^2], got {self.inertia}")


@dataclass(frozen=True)
class ContactState:
    """Contact quantities at one configuration, one entry per contact (world frame).

    Attributes
    ----------
    dn : ndarray (k,)
        Normal overlap δn [m] (contact exists iff > 0).
    dt : ndarray (k,)
        Tangential displacement δt [m].
    normals : ndarray (k, 2)
        Unit normals n_i from the pad centre into the object.
    tangents : ndarray (k, 2)
        Unit tangents t_i = Ĵ n_i.
    object_points : ndarray (k, 2)
        Overlap end points x_i on the object [m].
    pad_points : ndarray (k, 2)
        Overlap end points y_i on the pads [m].
    f_n, f_t : ndarray (k,)
        Normal and tangential force components [N].
    forces : ndarray (k, 2)
        Contact forces F_i on the object [N].
    """

    dn: np.ndarray
    dt: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    object_points: np.ndarray
    pad_points: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    forces: np.ndarray


@dataclass(frozen=True)
class Equilibrium:
    """Force balance at a grasp.

    Attributes
    ----------
    object_residual : ndarray (3,)
        Net force [N] and moment [N·m] on the object (zero at an equilibrium).
    tau_star : ndarray (n_g,)
        Feed-forward joint torques that balance the gripper [N·m or N].
    contacts : ContactState
        Contact quantities at ``q*``.
    """

    object_residual: np.ndarray
    tau_star: np.ndarray
    contacts: ContactState


@dataclass(frozen=True)
class Linearization:
    """Linearised grasp dynamics ``D Δq'' + Kd Δq' + Kp Δq = 0`` at an equilibrium.

    Attributes
    ----------
    D : ndarray (n, n)
        Mass matrix [kg, kg·m², …].
    Kp : ndarray (n, n)
        Stiffness matrix ``−∂Q/∂q`` (asymmetric in general).
    Kd : ndarray (n, n)
        Damping matrix ``−∂Q/∂q'``.
    A : ndarray (2n, 2n)
        State matrix ``[[0, I], [−D⁻¹Kp, −D⁻¹Kd]]``.
    residual : ndarray (n,)
        ``Q(q*, 0)``: zero at an equilibrium.
    """

    D: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    A: np.ndarray
    residual: np.ndarray

    @property
    def eigenvalues(self) -> np.ndarray:
        """Eigenvalues of A [1/s]."""
        return np.linalg.eigvals(self.A)

    @property
    def decay_rate(self) -> float:
        """σ = −max Re λ(A) [1/s]: positive iff the equilibrium is asymptotically stable."""
        return float(-np.max(self.eigenvalues.real))


# ---------------------------------------------------------------------------
# the model
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class _Contacts:
    """Symbolic contact kinematics (internal; shared with codesign.stability.Simulator)."""

    dn: ca.SX  # (k,) normal overlaps [m]
    walton_dt: ca.SX  # (k,) tangential displacement along the linear loading path [m]
    normals: ca.SX  # (2, k)
    object_points: ca.SX  # (2, k) x_i(q)
    pad_points: ca.SX  # (2, k) y_i(q)
    pad_jacobians: tuple  # k × (2, n_g): Jacobian of the pad-fixed point now at y_i
    radii: ca.SX  # (k,) effective radii R_i [m]


class GraspModel:
    """CasADi model of a grasp: one object, one gripper topology, one contact law.

    Built once; its Functions take every grasp-specific quantity as an input.

    Parameters
    ----------
    topology : codesign.kinematics.Topology
        The gripper (joints, links, pads and design dimensions).
    contact_law : codesign.contact.ContactLaw
        Force law of every contact (the material).
    controller : {"scalar", "diagonal", "full"}
        Structure of the PD controller (docs/theory/dynamics.rst).

    Attributes
    ----------
    n, n_g, k : int
        System DoF (3 + n_g), gripper joints, contacts (= pads).
    generalized_force : casadi.Function
        ``Q(q, qd, q_star, dims, gains, slopes, tau_star, points, normals, curvature,
        wrench, gravity, mass, inertia) -> Q``.
    mass_matrix : casadi.Function
        ``(q, dims, mass, inertia) -> D``.
    contact_state : casadi.Function
        ``(q, qd, q_star, dims, slopes, points, normals, curvature) -> dn, dt,
        contact_normals, tangents, object_points, pad_points, f_n, f_t, forces``.
    equilibrium_function : casadi.Function
        ``(q_star, dims, slopes, points, normals, curvature, wrench, gravity, mass)
        -> object_residual, tau_star``.
    linearization : casadi.Function
        ``(q_star, dims, gains, slopes, tau_star, points, normals, curvature, wrench,
        gravity, mass, inertia) -> D, Kp, Kd, A, residual``.
    """

    def __init__(self, topology: Topology, contact_law: ContactLaw, controller: str = "scalar"):
        if not isinstance(contact_law, ContactLaw):
            raise ModelError(f"GraspModel: contact_law must be a ContactLaw, got {contact_law!r}")
        self.topology = topology
        self.contact_law = contact_law
        self.kinematics = Kinematics(topology)
        self.n_g = topology.n_joints
        self.k = topology.n_pads
        self.n = 3 + self.n_g
        self.controller = Controller(controller, self.n_g)
        self.S = np.asarray(topology.S, dtype=float).reshape(self.n_g, self.n_g)
        self._build()

    # ---- symbols ----------------------------------------------------------
    def _symbols(self):
        n, k, nd = self.n, self.k, self.topology.n_dims
        return {
            "q": ca.SX.sym("q", n),
            "qd": ca.SX.sym("qd", n),
            "q_star": ca.SX.sym("q_star", n),
            "dims": ca.SX.sym("dims", nd),
            "gains": ca.SX.sym("gains", self.controller.n_gains),
            "slopes": ca.SX.sym("slopes", k),
            "tau_star": ca.SX.sym("tau_star", self.n_g),
            "points": ca.SX.sym("points", 2, k),
            "normals": ca.SX.sym("normals", 2, k),
            "curvature": ca.SX.sym("curvature", k),
            "wrench": ca.SX.sym("wrench", 3),
            "gravity": ca.SX.sym("gravity", 2),
            "mass": ca.SX.sym("mass"),
            "inertia": ca.SX.sym("inertia"),
        }

    def contact_kinematics(self, q, dims, points, normals, curvature) -> _Contacts:
        """Symbolic overlaps, normals and overlap end points at configuration ``q``.

        The tangential displacement here is undefined (path dependent); see
        :meth:`walton_displacement`.
        """
        fk = self.kinematics.forward(q_g=q[3:], dims=dims)
        frame = self.kinematics.pad_frame(q_g=q[3:], dims=dims)
        centres, radii = fk["pad_centres"], fk["pad_radii"]
        d, rot = q[:2], rotation_sx(q[2])
        dn, nrm, xs, ys, jacs, reff = [], [], [], [], [], []
        for i in range(self.k):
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
        return _Contacts(
            dn=ca.vertcat(*dn),
            walton_dt=ca.SX.zeros(self.k),
            normals=ca.horzcat(*nrm) if nrm else ca.SX(2, 0),
            object_points=ca.horzcat(*xs) if xs else ca.SX(2, 0),
            pad_points=ca.horzcat(*ys) if ys else ca.SX(2, 0),
            pad_jacobians=tuple(jacs),
            radii=ca.vertcat(*reff),
        )

    def walton_displacement(self, q, q_star, dims, slopes, geo_now: _Contacts, geo_star):
        """``δt_i(q)`` of docs/theory/model.rst (linear loading to ``q*``, then material points)."""
        frame_now = self.kinematics.pad_frame(q_g=q[3:], dims=dims)
        frame_star = self.kinematics.pad_frame(q_g=q_star[3:], dims=dims)
        rot_rel = rotation_sx(q[2] - q_star[2])
        dts = []
        for i in range(self.k):
            x_star = geo_star.object_points[:, i]
            y_star = geo_star.pad_points[:, i]
            t_star = perp(geo_star.normals[:, i])
            # object-fixed point that was at x_i(q*)
            x_mat = q[:2] + rot_rel @ (x_star - q_star[:2])
            # pad-fixed point that was at y_i(q*)
            o_now, o_star = frame_now["origin"][:, i], frame_star["origin"][:, i]
            phi_rel = frame_now["angle"][i] - frame_star["angle"][i]
            y_mat = o_now + rotation_sx(phi_rel) @ (y_star - o_star)
            dts.append(
                slopes[i] * geo_star.dn[i] + ca.dot(t_star, (y_mat - y_star) - (x_mat - x_star))
            )
        return ca.vertcat(*dts) if dts else ca.SX(0, 1)

    def _build(self):
        s = self._symbols()
        law = self.contact_law
        q, qd, q_star, dims = s["q"], s["qd"], s["q_star"], s["dims"]
        geo = (s["points"], s["normals"], s["curvature"])
        now = self.contact_kinematics(q, dims, *geo)
        star = self.contact_kinematics(q_star, dims, *geo)
        dt = self.walton_displacement(q, q_star, dims, s["slopes"], now, star)
        dn_dot = ca.jtimes(now.dn, q, qd)
        dt_dot = ca.jtimes(dt, q, qd)

        # ---- contact forces and their generalised forces ----
        # an overlap ≤ 0 means no contact: such a configuration is no grasp (callers
        # check δn > 0), but the clamp keeps NaN out of NLP iterates that pass there
        dn_safe = ca.fmax(now.dn, 1e-12)
        f_n = law.normal_force(now.radii, dn_safe, dn_dot)
        f_t = law.tangential_force(now.radii, dn_safe, dt, dt_dot)
        forces, q_contact = [], ca.SX.zeros(self.n)
        for i in range(self.k):
            n_i = now.normals[:, i]
            F = f_n[i] * n_i + f_t[i] * perp(n_i)  # force on the object
            arm = now.object_points[:, i] - q[:2]
            q_i = ca.vertcat(F, cross(arm, F), -now.pad_jacobians[i].T @ F)
            q_contact = q_contact + q_i
            forces.append(F)
        forces = ca.horzcat(*forces) if forces else ca.SX(2, 0)

        # ---- controller, loads, gravity ----
        kp_c, kd_c = self.controller.matrices(s["gains"], self.S)
        tau_ctrl = s["tau_star"]
        if self.n_g:
            tau_ctrl = tau_ctrl - kp_c @ (q[3:] - q_star[3:]) - kd_c @ qd[3:]
        grav_g = self.kinematics.gravity_force(q_g=q[3:], dims=dims, gravity=s["gravity"])["tau_g"]
        q_other = ca.vertcat(
            s["wrench"][:2] + s["mass"] * s["gravity"], s["wrench"][2], tau_ctrl + grav_g
        )
        Q = q_contact + q_other

        # ---- mass matrix ----
        d_g = self.kinematics.mass_matrix(q_g=q[3:], dims=dims)["D_g"]
        D = ca.diagcat(s["mass"], s["mass"], s["inertia"], d_g)

        names = list(s)
        self.generalized_force = ca.Function(
            "generalized_force", [s[k] for k in names], [Q], names, ["Q"]
        )
        self.mass_matrix = ca.Function(
            "mass_matrix",
            [q, dims, s["mass"], s["inertia"]],
            [D],
            ["q", "dims", "mass", "inertia"],
            ["D"],
        )
        state_in = ["q", "qd", "q_star", "dims", "slopes", "points", "normals", "curvature"]
        tangents = ca.horzcat(*[perp(now.normals[:, i]) for i in range(self.k)])
        self.contact_state = ca.Function(
            "contact_state",
            [s[k] for k in state_in],
            [now.dn, dt, now.normals, tangents, now.object_points, now.pad_points, f_n, f_t,
             forces],
            state_in,
            ["dn", "dt", "contact_normals", "tangents", "object_points", "pad_points", "f_n",
             "f_t", "forces"],
        )  # fmt: skip

        # ---- equilibrium: object balance and feed-forward torque at q* ----
        def sub(expr):  # evaluate at the equilibrium: q = q*, q' = 0
            return ca.substitute(expr, ca.vertcat(q, qd), ca.vertcat(q_star, ca.SX.zeros(self.n)))

        q_no_ctrl = q_contact + ca.vertcat(
            s["wrench"][:2] + s["mass"] * s["gravity"], s["wrench"][2], grav_g
        )
        q_no_ctrl_star = sub(q_no_ctrl)
        eq_in = ["q_star", "dims", "slopes", "points", "normals", "curvature", "wrench",
                 "gravity", "mass"]  # fmt: skip
        self.equilibrium_function = ca.Function(
            "equilibrium",
            [s[k] for k in eq_in],
            [q_no_ctrl_star[:3], -q_no_ctrl_star[3:]],
            eq_in,
            ["object_residual", "tau_star"],
        )

        # ---- linearisation by automatic differentiation ----
        Kp = sub(-ca.jacobian(Q, q))
        Kd = sub(-ca.jacobian(Q, qd))
        D_star = sub(D)
        A = ca.vertcat(
            ca.horzcat(ca.SX.zeros(self.n, self.n), ca.SX.eye(self.n)),
            ca.horzcat(-ca.solve(D_star, Kp), -ca.solve(D_star, Kd)),
        )
        lin_in = [k for k in names if k not in ("q", "qd")]
        self.linearization = ca.Function(
            "linearization",
            [s[k] for k in lin_in],
            [D_star, Kp, Kd, A, sub(Q)],
            lin_in,
            ["D", "Kp", "Kd", "A", "residual"],
        )
        self._symbol_table = s

    # ---- numeric convenience ------------------------------------------------
    def _inputs(self, point: GraspPoint, tau_star=None) -> dict:
        if point.q.shape != (self.n,):
            raise ModelError(f"GraspPoint: q must have {self.n} entries, got {point.q.shape}")
        if point.geometry.k != self.k:
            raise ModelError(
                f"GraspPoint: the topology has {self.k} pads, the geometry {point.geometry.k}"
            )
        if point.gains.size != self.controller.n_gains:
            raise ModelError(
                f"GraspPoint: controller {self.controller.structure!r} takes "
                f"{self.controller.n_gains} gains {self.controller.gain_names}, "
                f"got {point.gains.size}"
            )
        if point.slopes.shape != (self.k,):
            raise ModelError(f"GraspPoint: slopes must have {self.k} entries")
        return {
            "q_star": point.q,
            "dims": point.dims,
            "gains": point.gains,
            "slopes": point.slopes,
            "tau_star": tau_star if tau_star is not None else point.tau_star,
            "points": point.geometry.points.T,
            "normals": point.geometry.normals.T,
            "curvature": point.geometry.curvature,
            "wrench": point.wrench,
            "gravity": point.gravity,
            "mass": point.mass,
            "inertia": point.inertia,
        }

    def equilibrium(self, point: GraspPoint) -> Equilibrium:
        """Object force balance and the balancing feed-forward torque at ``point.q``."""
        inp = self._inputs(point, tau_star=np.zeros(self.n_g))
        out = self.equilibrium_function(**{k: inp[k] for k in self.equilibrium_function.name_in()})
        return Equilibrium(
            object_residual=np.array(out["object_residual"]).ravel(),
            tau_star=np.array(out["tau_star"]).ravel(),
            contacts=self.contacts(point, point.q),
        )

    def contacts(self, point: GraspPoint, q, qd=None) -> ContactState:
        """Contact quantities at configuration ``q`` (velocity ``qd``) of a grasp."""
        inp = self._inputs(point, tau_star=np.zeros(self.n_g))
        qd = np.zeros(self.n) if qd is None else qd
        out = self.contact_state(
            q=q, qd=qd, **{k: inp[k] for k in self.contact_state.name_in()[2:]}
        )
        vec = lambda name: np.array(out[name]).ravel()  # noqa: E731
        mat = lambda name: np.array(out[name]).T.reshape(self.k, 2)  # noqa: E731
        return ContactState(
            dn=vec("dn"),
            dt=vec("dt"),
            normals=mat("contact_normals"),
            tangents=mat("tangents"),
            object_points=mat("object_points"),
            pad_points=mat("pad_points"),
            f_n=vec("f_n"),
            f_t=vec("f_t"),
            forces=mat("forces"),
        )

    def balanced_tau(self, point: GraspPoint) -> np.ndarray:
        """``point.tau_star``, or the feed-forward torque that balances the gripper."""
        if point.tau_star is not None:
            return point.tau_star
        return self.equilibrium(point).tau_star

    def force(self, point: GraspPoint, q, qd) -> np.ndarray:
        """Numeric generalised force ``Q(q, qd)`` of a grasp."""
        inp = self._inputs(point, tau_star=self.balanced_tau(point))
        return np.array(self.generalized_force(q=q, qd=qd, **inp)["Q"]).ravel()

    def linearize(self, point: GraspPoint) -> Linearization:
        """D, Kp, Kd and A at ``point`` by automatic differentiation."""
        inp = self._inputs(point, tau_star=self.balanced_tau(point))
        out = self.linearization(**inp)
        return Linearization(**{k: np.array(out[k]) for k in ("D", "Kp", "Kd", "A")},
                             residual=np.array(out["residual"]).ravel())  # fmt: skip

    def place_object_contacts(self, q, dims, dn, normals_world, curvature) -> ContactGeometry:
        """Contact geometry that puts the object's contacts under the pads at ``q``.

        Inverse of the pad placement of docs/theory/model.rst: the contact point of pad i is
        ``p_i = y_cc,i − (r_i − δn_i) ν_i`` (world), expressed in the body frame of
        an object at pose ``q[:3]``.

        Parameters
        ----------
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
        q = np.asarray(q, dtype=float)
        fk = self.kinematics.forward(q_g=q[3:], dims=np.asarray(dims, dtype=float))
        centres = np.array(fk["pad_centres"]).reshape(2, self.k).T
        radii = np.array(fk["pad_radii"]).ravel()
        nu = np.asarray(normals_world, dtype=float).reshape(self.k, 2)
        nu = nu / np.linalg.norm(nu, axis=1, keepdims=True)
        p_world = centres - (radii - np.asarray(dn, dtype=float))[:, None] * nu
        c, s_ = np.cos(q[2]), np.sin(q[2])
        rot_t = np.array([[c, s_], [-s_, c]])
        return ContactGeometry(
            points=(p_world - q[:2]) @ rot_t.T,
            normals=nu @ rot_t.T,
            curvature=np.asarray(curvature, dtype=float),
        )
