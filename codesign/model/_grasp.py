"""The grasp model: one object, one gripper topology, one contact law (private;
re-exported by :mod:`codesign.model`).

Assembles, once per (topology, contact law, controller), the named CasADi
Functions of the generalised force, the mass matrix, the contact state, the
equilibrium and the linearisation from the shared contact kinematics
(:mod:`codesign.model._contacts`) and generalised forces
(:mod:`codesign.model._forces`), and evaluates them numerically at a
:class:`~codesign.model.GraspPoint`.

Import convention::

    import codesign as cds
    model = cds.model.GraspModel(topology, law)
"""

from __future__ import annotations

import casadi as ca
import numpy as np

from codesign._util import perp
from codesign.contact import ContactLaw
from codesign.errors import ModelError
from codesign.kinematics import Kinematics, Topology
from codesign.model._contacts import (
    ContactKinematics,
    contact_kinematics,
    place_object_contacts,
    walton_displacement,
)
from codesign.model._controller import Controller
from codesign.model._forces import applied_force, contact_generalized_force, grasp_symbols
from codesign.model._records import (
    ContactGeometry,
    ContactState,
    Equilibrium,
    GraspPoint,
    Linearization,
)

__all__ = ["GraspModel"]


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
        self.controller = Controller(controller, self.n_g, S=topology.S)
        self._build()

    @property
    def S(self) -> np.ndarray:
        """Skew matrix of the topology (n_g × n_g), the controller's :attr:`Controller.S`."""
        return self.controller.S

    # ---- symbolic parts ---------------------------------------------------
    def contact_kinematics(self, q, dims, points, normals, curvature) -> ContactKinematics:
        """Symbolic overlaps, normals and overlap end points at ``q`` (:func:`contact_kinematics`).

        The tangential displacement here is undefined (path dependent); see
        :meth:`walton_displacement`.
        """
        return contact_kinematics(self.kinematics, q, dims, points, normals, curvature)

    def walton_displacement(self, q, q_star, dims, slopes, geo_now, geo_star):
        """``δt_i(q)`` of docs/theory/model.rst (:func:`walton_displacement`; no ``geo_now``)."""
        return walton_displacement(self.kinematics, q, q_star, dims, slopes, geo_star)

    def _build(self):
        s = grasp_symbols(self)
        q, qd, q_star, dims = s["q"], s["qd"], s["q_star"], s["dims"]
        geo = (s["points"], s["normals"], s["curvature"])
        now = self.contact_kinematics(q, dims, *geo)
        star = self.contact_kinematics(q_star, dims, *geo)
        dt = walton_displacement(self.kinematics, q, q_star, dims, s["slopes"], star)
        f_n, f_t, forces, q_contact = self._contact_forces(s, now, dt)
        loads = (dims, s["wrench"], s["gravity"], s["mass"])
        tau_ctrl = self.controller.torque(s["gains"], q[3:], qd[3:], q_star[3:], s["tau_star"])
        Q = q_contact + applied_force(self.kinematics, q, *loads, joint_torque=tau_ctrl)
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
        q_no_ctrl = q_contact + applied_force(self.kinematics, q, *loads)
        self._build_equilibrium(s, q_no_ctrl)
        self._build_linearization(s, Q, D)

    def _contact_forces(self, s, now: ContactKinematics, dt):
        """Contact force components, forces on the object and their generalised force."""
        law = self.contact_law
        q, qd = s["q"], s["qd"]
        dn_dot = ca.jtimes(now.dn, q, qd)
        dt_dot = ca.jtimes(dt, q, qd)
        # an overlap ≤ 0 means no contact: such a configuration is no grasp (callers
        # check δn > 0), but the clamp keeps NaN out of NLP iterates that pass there
        dn_safe = ca.fmax(now.dn, 1e-12)
        f_n = law.normal_force(now.radii, dn_safe, dn_dot)
        f_t = law.tangential_force(now.radii, dn_safe, dt, dt_dot)
        forces, q_contact = [], ca.SX.zeros(self.n)
        for i in range(self.k):
            F, q_i = contact_generalized_force(
                q, f_n[i], f_t[i], now.normals[:, i], now.object_points[:, i], now.pad_jacobians[i]
            )
            q_contact = q_contact + q_i
            forces.append(F)
        return f_n, f_t, ca.horzcat(*forces) if forces else ca.SX(2, 0), q_contact

    def _at_equilibrium(self, s, expr):
        """``expr`` evaluated at the equilibrium: q = q*, q' = 0."""
        q, qd = s["q"], s["qd"]
        return ca.substitute(expr, ca.vertcat(q, qd), ca.vertcat(s["q_star"], ca.SX.zeros(self.n)))

    def _build_equilibrium(self, s, q_no_ctrl):
        """Object balance and the feed-forward torque that balances the gripper at q*."""
        q_no_ctrl_star = self._at_equilibrium(s, q_no_ctrl)
        eq_in = ["q_star", "dims", "slopes", "points", "normals", "curvature", "wrench",
                 "gravity", "mass"]  # fmt: skip
        self.equilibrium_function = ca.Function(
            "equilibrium",
            [s[k] for k in eq_in],
            [q_no_ctrl_star[:3], -q_no_ctrl_star[3:]],
            eq_in,
            ["object_residual", "tau_star"],
        )

    def _build_linearization(self, s, Q, D):
        """D, Kp, Kd, A and the residual at q* by automatic differentiation."""
        sub = lambda expr: self._at_equilibrium(s, expr)  # noqa: E731
        Kp = sub(-ca.jacobian(Q, s["q"]))
        Kd = sub(-ca.jacobian(Q, s["qd"]))
        D_star = sub(D)
        A = ca.vertcat(
            ca.horzcat(ca.SX.zeros(self.n, self.n), ca.SX.eye(self.n)),
            ca.horzcat(-ca.solve(D_star, Kp), -ca.solve(D_star, Kd)),
        )
        lin_in = [k for k in s if k not in ("q", "qd")]
        self.linearization = ca.Function(
            "linearization",
            [s[k] for k in lin_in],
            [D_star, Kp, Kd, A, sub(Q)],
            lin_in,
            ["D", "Kp", "Kd", "A", "residual"],
        )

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

        See :func:`codesign.model.place_object_contacts` (the parameters are the same).
        """
        return place_object_contacts(self.kinematics, q, dims, dn, normals_world, curvature)
