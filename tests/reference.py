"""A second, deliberately plain implementation of the planar grasp's linearisation.

Written from the theory pages (docs/theory/: model, contact, dynamics, stability), not
from ``codesign.model``: numpy only (no CasADi), and no import of ``codesign.model`` or
``codesign.kinematics``. A topology is read as a description (duck typing: its chains,
joints, links, pads, dimension names and skew matrix ``S``); a contact law as the
parameters of its ``describe()``; a grasp as the fields of a grasp point (``q``, ``dims``,
``gains``, ``geometry.points/normals/curvature``, ``slopes``, ``mass``, ``inertia``,
``tau_star``, ``wrench``, ``gravity``). Everything else is computed here:

- forward kinematics of the serial chains, with the joint torque of a force at a
  point from docs/theory/dynamics.rst (revolute ``(p − o_j) × F``, prismatic ``a_jᵀF``); the
  mass matrix from the same point Jacobians (uniform bars ``m L²/12``, pads as
  point masses plus disks ``½ m r²``);
- the contact frame from the object's boundary (docs/theory/model.rst): the osculating
  circle's centre ``x_cc = p − ρν`` (a flat edge as its own case),
  ``n = (x_cc − y_cc)/|x_cc − y_cc|``, ``δn = ρ + r − |x_cc − y_cc|``, the overlap's
  end points ``x = x_cc − ρn``, ``y = y_cc + rn``;
- Hertz–Walton forces at those end points (docs/theory/contact.rst), Walton's ``δt`` with the
  material points at the ends (docs/theory/model.rst), damping on ``δn'`` and ``δt'``;
- the object's balance and the chain's feed-forward torque;
- ``Kp = −∂Q/∂q`` by complex-step differentiation (no subtractive cancellation:
  exact to rounding), ``Kd = −∂Q/∂q'`` from the damping forces, which are linear in
  the rates, with the rates ``∇δn·q'``, ``∇δt·q'`` again by complex step;
- the criterion of docs/theory/stability.rst with ``D^{-1/2}`` from ``scipy.linalg.sqrtm``.

Every function is written so that a complex configuration propagates (no
``abs``, ``norm`` or branches on values), which is what the complex step needs.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace

import numpy as np
from scipy.linalg import sqrtm

J_HAT = np.array([[0.0, -1.0], [1.0, 0.0]])  # rotation by +90°
STEP = 1e-30  # complex step [unit of the coordinate]: any tiny value is exact


def rot(angle):
    """2×2 rotation matrix (complex-safe)."""
    c, s = np.cos(angle), np.sin(angle)
    return np.array([[c, -s], [s, c]])


def cross(a, b):
    """z-component of the planar cross product."""
    return a[0] * b[1] - a[1] * b[0]


def perp(v):
    """Ĵ v."""
    return np.array([-v[1], v[0]])


# ---------------------------------------------------------------------------
# contact law (docs/theory/contact.rst)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Law:
    """Hertz–Walton (or linear springs, or Hertz + stick spring) from a law's parameters."""

    kind: str
    params: dict

    @classmethod
    def of(cls, law) -> Law:
        """Read a contact law's parameters (its ``describe()``), nothing else."""
        d = dict(law.describe())
        return cls(kind=d.pop("law"), params=d)

    def _scale(self):
        return 0.5 if self.params.get("pairing", "elastic-rigid") == "identical" else 1.0

    def k_n(self, R):
        """Hertz constant ``8 G √R / (3 (1 − ν))`` [N/m^1.5]."""
        p = self.params
        return self._scale() * 8.0 * p["G"] * np.sqrt(R) / (3.0 * (1.0 - p["nu"]))

    def k_t(self, R):
        """Walton constant ``16 G √R / (3 (2 − ν))`` [N/m^1.5]."""
        p = self.params
        return self._scale() * 16.0 * p["G"] * np.sqrt(R) / (3.0 * (2.0 - p["nu"]))

    def elastic(self, R, dn, dt):
        """Elastic ``(f_n, f_t)`` [N]."""
        if self.kind == "HertzWalton":
            return self.k_n(R) * dn * np.sqrt(dn), self.k_t(R) * np.sqrt(dn) * dt
        if self.kind == "HertzCoulomb":
            return self.k_n(R) * dn * np.sqrt(dn), self.params["k_stick"] * dt
        if self.kind == "LinearSpring":
            return self.params["k_n"] * dn, self.params["k_t"] * dt
        raise ValueError(f"reference: unknown law {self.kind!r}")

    def potential(self, R, dn, s):
        """Elastic energy [J] of a conservative law (Walton's is path dependent: no potential)."""
        if self.kind == "HertzCoulomb":
            return 0.4 * self.k_n(R) * dn**2.5 + 0.5 * self.params["k_stick"] * s**2
        if self.kind == "LinearSpring":
            return 0.5 * self.params["k_n"] * dn**2 + 0.5 * self.params["k_t"] * s**2
        raise ValueError(f"reference: {self.kind} has no elastic potential")

    def slope_bound(self):
        """Largest loading slope ``|c|`` inside the friction cone (docs/theory/contact.rst)."""
        p = self.params
        if self.kind == "HertzWalton":
            return p["mu"] * (2.0 - p["nu"]) / (2.0 * (1.0 - p["nu"]))
        if self.kind == "LinearSpring":
            return p["mu"] * p["k_n"] / p["k_t"]
        raise ValueError(f"reference: no state-free slope bound for {self.kind}")

    def damping_weight(self, dn):
        """1 (linear viscous) or δn (the multi-contact paper's scaled damping)."""
        return 1.0 if self.params.get("damping", "linear") == "linear" else dn

    def penetration(self, R, f_n):
        """Inverse Hertz law ``δn = (f_n/k_n)^{2/3}`` [m]."""
        return (f_n / self.k_n(R)) ** (2.0 / 3.0)


# ---------------------------------------------------------------------------
# kinematics of the chains (docs/theory/model.rst, §4)
# ---------------------------------------------------------------------------


@dataclass
class _Joint:
    index: int
    kind: str
    origin: np.ndarray
    axis: np.ndarray | None  # prismatic direction of travel


@dataclass
class _Body:
    com: np.ndarray
    mass: float
    inertia: float
    joints: list  # the joints that move it


@dataclass
class _PadPose:
    centre: np.ndarray
    radius: float
    origin: np.ndarray  # origin of the body the pad is fixed to
    angle: object  # angle of that body's frame
    joints: list


class Reference:
    """The grasp of one topology under one contact law, in plain numpy.

    Parameters
    ----------
    topology : object
        A topology description (``chains``, ``dimension_names``, ``S``).
    law : object
        A contact law (only its ``describe()`` is read).
    """

    def __init__(self, topology, law):
        self.topology = topology
        self.law = Law.of(law)
        self.names = list(topology.dimension_names)
        self.n_g = sum(len(c.joints) for c in topology.chains)
        self.k = sum(len(c.pads) for c in topology.chains)
        self.n = 3 + self.n_g
        self.S = np.asarray(topology.S, dtype=float).reshape(self.n_g, self.n_g)

    # ---- forward kinematics --------------------------------------------------
    def _val(self, v, dims):
        return dims[self.names.index(v)] if isinstance(v, str) else float(v)

    def chain_pose(self, q_g, dims):
        """Joints, bodies (links and pads) and pad poses at ``(q_g, dims)``."""
        joints, bodies, pads = [], [], []
        j = 0
        for chain in self.topology.chains:
            pos = np.array([self._val(chain.base_x, dims), self._val(chain.base_y, dims)])
            phi = self._val(chain.base_angle, dims)
            frames = [(pos, phi)]
            moving = []
            for joint, link in zip(chain.joints, chain.links, strict=True):
                if joint.kind == "revolute":
                    jt = _Joint(j, "revolute", pos, None)
                    phi = phi + q_g[j] + joint.offset
                else:
                    a = phi + joint.axis_angle
                    axis = np.array([np.cos(a), np.sin(a)])
                    jt = _Joint(j, "prismatic", pos, axis)
                    pos = pos + (q_g[j] + joint.offset) * axis
                joints.append(jt)
                moving = [*moving, jt]
                j += 1
                length = self._val(link.length, dims)
                u = np.array([np.cos(phi), np.sin(phi)])
                mass = link.linear_density * length
                bodies.append(_Body(pos + 0.5 * length * u, mass, mass * length**2 / 12, moving))
                frames.append((pos, phi))
                pos = pos + length * u
            for pad in chain.pads:
                origin, angle = frames[pad.link + 1]
                offset = np.array([self._val(pad.along, dims), self._val(pad.across, dims)])
                centre = origin + rot(angle) @ offset
                radius = self._val(pad.radius, dims)
                on = [] if pad.link < 0 else moving[: pad.link + 1]
                pads.append(_PadPose(centre, radius, origin, angle, on))
                if pad.link >= 0 and pad.mass > 0:
                    bodies.append(_Body(centre, pad.mass, 0.5 * pad.mass * radius**2, on))
        return joints, bodies, pads

    @staticmethod
    def point_jacobian(p, joints, n_g):
        """Velocity of a point ``p`` moved by ``joints`` per unit joint rate: (2, n_g)."""
        J = np.zeros((2, n_g), dtype=np.result_type(p, *[jt.origin for jt in joints], float))
        for jt in joints:
            J[:, jt.index] = perp(p - jt.origin) if jt.kind == "revolute" else jt.axis
        return J

    def torque(self, F, p, joints):
        """Joint torques of a force ``F`` at point ``p`` (theory: dynamics), shape (n_g,)."""
        return self.point_jacobian(p, joints, self.n_g).T @ F

    def mass_matrix(self, q_g, dims, mass, inertia):
        """``D = blkdiag(m, m, I_B, D_g)`` with ``D_g = Σ m J_vᵀJ_v + I J_ωᵀJ_ω``."""
        _, bodies, _ = self.chain_pose(q_g, dims)
        D_g = np.zeros((self.n_g, self.n_g))
        for b in bodies:
            Jv = self.point_jacobian(b.com, b.joints, self.n_g)
            Jw = np.zeros(self.n_g)
            for jt in b.joints:
                Jw[jt.index] = 1.0 if jt.kind == "revolute" else 0.0
            D_g += b.mass * Jv.T @ Jv + b.inertia * np.outer(Jw, Jw)
        D = np.zeros((self.n, self.n))
        D[:3, :3] = np.diag([mass, mass, inertia])
        D[3:, 3:] = D_g
        return D

    # ---- contact frames (docs/theory/model.rst) ----------------------------------------
    def contacts(self, q, dims, geometry):
        """Per contact: normal n, tangent t, overlap δn, end points x, y, effective radius R."""
        q = np.asarray(q)
        _, _, pads = self.chain_pose(q[3:], dims)
        d, R_obj = q[:2], rot(q[2])
        out = []
        for i, pad in enumerate(pads):
            p = d + R_obj @ np.asarray(geometry.points[i], dtype=float)
            nu = R_obj @ np.asarray(geometry.normals[i], dtype=float)
            kappa, r, y_cc = float(geometry.curvature[i]), pad.radius, pad.centre
            if kappa > 0:
                rho = 1.0 / kappa
                x_cc = p - rho * nu
                diff = x_cc - y_cc
                dist = np.sqrt(diff @ diff)
                n = diff / dist
                dn = rho + r - dist
                x = x_cc - rho * n
                R = rho * r / (rho + r)
            else:  # flat edge
                n = -nu
                dn = r - nu @ (y_cc - p)
                x = y_cc + (r - dn) * n
                R = r
            out.append({"n": n, "t": J_HAT @ n, "dn": dn, "x": x, "y": y_cc + r * n, "R": R,
                        "pad": pad})  # fmt: skip
        return out

    def place_contacts(self, q, dims, dn, normals_world):
        """Body-frame contact points and normals that give overlaps ``dn`` under the pads.

        docs/theory/model.rst: ``y_cc = p + (r − δn) ν`` (curved and flat alike).
        """
        _, _, pads = self.chain_pose(np.asarray(q)[3:], dims)
        nu = np.asarray(normals_world, dtype=float)
        nu = nu / np.linalg.norm(nu, axis=1, keepdims=True)
        p = np.array([pad.centre - (pad.radius - dn[i]) * nu[i] for i, pad in enumerate(pads)])
        Rt = rot(q[2]).T
        return (p - q[:2]) @ Rt.T, nu @ Rt.T

    # ---- Walton's tangential displacement (docs/theory/model.rst) -----------------------
    def walton_dt(self, q, point, star=None):
        """``δt_i(q) = c_i δn_i* + t_i*ᵀ[(Y_i(q) − y_i*) − (X_i(q) − x_i*)]``."""
        q = np.asarray(q)
        q_star = np.asarray(point.q, dtype=float)
        star = star or self.contacts(q_star, point.dims, point.geometry)
        _, _, pads = self.chain_pose(q[3:], point.dims)
        out = []
        for i, (s, pad) in enumerate(zip(star, pads, strict=True)):
            X = q[:2] + rot(q[2] - q_star[2]) @ (s["x"] - q_star[:2])
            pad_star = s["pad"]
            Y = pad.origin + rot(pad.angle - pad_star.angle) @ (s["y"] - pad_star.origin)
            out.append(point.slopes[i] * s["dn"] + s["t"] @ ((Y - s["y"]) - (X - s["x"])))
        return out

    # ---- generalised forces (docs/theory/dynamics.rst) ------------------------------------
    def controller(self, gains):
        """(Kp_c, Kd_c) of the scalar PD controller of docs/theory/dynamics.rst."""
        if self.n_g == 0:
            return np.zeros((0, 0)), np.zeros((0, 0))
        kps, kpas, kds, kdas = np.asarray(gains, dtype=float)
        eye = np.eye(self.n_g)
        return kps * eye + kpas * self.S, kds * eye + kdas * self.S

    def _contact_q(self, F, c, d):
        """Generalised force of a contact force F on the object at x and −F on the pad at y."""
        q_obj = np.concatenate([F, [cross(c["x"] - d, F)]])
        return np.concatenate([q_obj, self.torque(-F, c["y"], c["pad"].joints)])

    def elastic_force(self, q, point, with_controller=True, tau_star=None):
        """``Q(q, 0)``: contacts (elastic), loads, gravity, feed-forward and PD stiffness."""
        q = np.asarray(q)
        star = self.contacts(np.asarray(point.q, dtype=float), point.dims, point.geometry)
        now = self.contacts(q, point.dims, point.geometry)
        dts = self.walton_dt(q, point, star)
        Q = np.zeros(self.n, dtype=q.dtype if np.iscomplexobj(q) else float)
        for c, dt in zip(now, dts, strict=True):
            f_n, f_t = self.law.elastic(c["R"], c["dn"], dt)
            Q = Q + self._contact_q(f_n * c["n"] + f_t * c["t"], c, q[:2])
        Q = Q + self.load_force(q, point)
        if with_controller and self.n_g:
            kp_c, _ = self.controller(point.gains)
            tau = self.tau_star(point) if tau_star is None else tau_star
            Q[3:] = Q[3:] + tau - kp_c @ (q[3:] - np.asarray(point.q, dtype=float)[3:])
        return Q

    def load_force(self, q, point):
        """External wrench and gravity (object weight; link and pad weights on the joints)."""
        q = np.asarray(q)
        g = np.asarray(point.gravity, dtype=float)
        w = np.asarray(point.wrench, dtype=float)
        Q = np.zeros(self.n, dtype=q.dtype if np.iscomplexobj(q) else float)
        Q[:2] = w[:2] + point.mass * g
        Q[2] = w[2]
        _, bodies, _ = self.chain_pose(q[3:], point.dims)
        for b in bodies:
            Q[3:] = Q[3:] + self.torque(b.mass * g, b.com, b.joints)
        return Q

    def tau_star(self, point):
        """Feed-forward torque balancing the chain at ``q*`` (``point.tau_star`` if given)."""
        if point.tau_star is not None:
            return np.asarray(point.tau_star, dtype=float)
        return -self.elastic_force(point.q, point, with_controller=False)[3:]

    def contact_forces(self, q, point):
        """``(f_n, f_t)`` of every contact at configuration ``q`` (at rest), shape (k, 2) [N]."""
        contacts = self.contacts(q, point.dims, point.geometry)
        dts = self.walton_dt(q, point)
        return np.array([self.law.elastic(c["R"], c["dn"], dt)
                         for c, dt in zip(contacts, dts, strict=True)])  # fmt: skip

    def object_residual(self, point):
        """Net force and moment on the object at ``q*`` [N, N, N·m] (zero at equilibrium)."""
        return self.elastic_force(point.q, point, with_controller=False)[:3]

    def force(self, q, qd, point):
        """``Q(q, q')``: :meth:`elastic_force` plus contact damping and the PD damping.

        The rates ``δn' = ∇δn·q'`` and ``δt' = ∇δt·q'`` are directional derivatives,
        taken by one complex step along ``q'``.
        """
        q, qd = np.asarray(q, dtype=float), np.asarray(qd, dtype=float)
        star = self.contacts(np.asarray(point.q, dtype=float), point.dims, point.geometry)
        z = q + 1j * STEP * qd
        dn_dot = np.imag([c["dn"] for c in self.contacts(z, point.dims, point.geometry)]) / STEP
        dt_dot = np.imag(self.walton_dt(z, point, star)) / STEP
        Q = self.elastic_force(q, point)
        p = self.law.params
        for i, c in enumerate(self.contacts(q, point.dims, point.geometry)):
            w = self.law.damping_weight(c["dn"])
            F = w * (p["b_n"] * dn_dot[i] * c["n"] + p["b_t"] * dt_dot[i] * c["t"])
            Q = Q + self._contact_q(F, c, q[:2])
        if self.n_g:
            Q[3:] = Q[3:] - self.controller(point.gains)[1] @ qd[3:]
        return Q

    # ---- linearisation -------------------------------------------------------
    def _complex_jacobian(self, fun, x):
        x = np.asarray(x, dtype=float)
        cols = []
        for j in range(x.size):
            e = np.zeros(x.size, dtype=complex)
            e[j] = 1j * STEP
            cols.append(np.imag(np.asarray(fun(x + e))) / STEP)
        return np.array(cols).T

    def linearize(self, point):
        """``D, Kp, Kd, A`` and the residual ``Q(q*, 0)`` at a grasp point."""
        q_star = np.asarray(point.q, dtype=float)
        tau = self.tau_star(point)
        Kp = -self._complex_jacobian(lambda q: self.elastic_force(q, point, tau_star=tau), q_star)
        # damping forces: linear in the rates δn' = ∇δn·q', δt' = ∇δt·q'
        star = self.contacts(q_star, point.dims, point.geometry)
        grad_dn, grad_dt = self.gradients(point)
        p = self.law.params
        Kd = np.zeros((self.n, self.n))
        for i, c in enumerate(star):
            w = self.law.damping_weight(c["dn"])
            for j in range(self.n):
                F = w * (p["b_n"] * grad_dn[i, j] * c["n"] + p["b_t"] * grad_dt[i, j] * c["t"])
                Kd[:, j] -= self._contact_q(F, c, q_star[:2])
        if self.n_g:
            Kd[3:, 3:] += self.controller(point.gains)[1]
        D = self.mass_matrix(q_star[3:], point.dims, point.mass, point.inertia)
        return Linear(D=D, Kp=Kp, Kd=Kd, residual=self.elastic_force(q_star, point, tau_star=tau))

    def gradients(self, point):
        """``(∇δn, ∇δt)`` at ``q*``, each (k, n)."""
        q_star = np.asarray(point.q, dtype=float)
        star = self.contacts(q_star, point.dims, point.geometry)
        grad_dn = self._complex_jacobian(
            lambda q: [c["dn"] for c in self.contacts(q, point.dims, point.geometry)], q_star
        )
        grad_dt = self._complex_jacobian(lambda q: self.walton_dt(q, point, star), q_star)
        return grad_dn, grad_dt


@dataclass(frozen=True)
class Linear:
    """The reference's linearisation ``D Δq'' + Kd Δq' + Kp Δq = 0``."""

    D: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    residual: np.ndarray

    @property
    def A(self):
        n = self.D.shape[0]
        M = np.linalg.solve(self.D, np.hstack([self.Kp, self.Kd]))
        return np.block([[np.zeros((n, n)), np.eye(n)], [-M[:, :n], -M[:, n:]]])

    @property
    def decay_rate(self):
        """σ = −max Re λ(A) [1/s]."""
        return float(-np.max(np.linalg.eigvals(self.A).real))


# ---------------------------------------------------------------------------
# grasps
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Geometry:
    """Contact points, outward normals (body frame) and curvatures of the object."""

    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray


@dataclass(frozen=True)
class Point:
    """A grasp: the same fields as a model's grasp point."""

    q: np.ndarray
    dims: np.ndarray
    gains: np.ndarray
    geometry: Geometry
    slopes: np.ndarray
    mass: float
    inertia: float
    tau_star: np.ndarray | None = None
    wrench: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(2))


def random_equilibrium(ref: Reference, rng, *, slopes=None, gains=None, gravity=(0.0, -9.81),
                       flat_first=True) -> Point:  # fmt: skip
    """A random grasp in contact at every pad, made an equilibrium by the reference.

    Joints near their nominal values, the object at a random pose near the whole-arm paper's
    (20, 170) mm, every contact placed under its pad (docs/theory/model.rst) with a random
    outward normal, overlap 0.3–1.5 mm and radius of curvature ≤ 0.5 m (the first
    one flat), loading slopes within half the friction bound; the external wrench
    cancels the object's net load as the reference computes it.
    """
    topo = ref.topology
    q_g = np.asarray(topo.q_nominal, dtype=float) + 0.2 * rng.uniform(-1, 1, ref.n_g)
    pose = np.array([0.02, 0.17, 0.0]) + rng.uniform(-0.02, 0.02, 3)
    q = np.concatenate([pose, q_g])
    dims = np.asarray(topo.dimension_nominal, dtype=float)
    angles = rng.uniform(0, 2 * np.pi, ref.k)
    dn = rng.uniform(3e-4, 1.5e-3, ref.k)
    curvature = rng.uniform(2.0, 15.0, ref.k)
    if flat_first:
        curvature[0] = 0.0
    points, normals = ref.place_contacts(q, dims, dn, np.column_stack([np.cos(angles),
                                                                      np.sin(angles)]))  # fmt: skip
    if slopes is None:
        slopes = rng.uniform(-0.5, 0.5, ref.k) * ref.law.slope_bound()
    if gains is None:
        gains = rng.uniform(1.0, 50.0, 4) if ref.n_g else np.zeros(0)
    point = Point(q=q, dims=dims, gains=np.asarray(gains, dtype=float),
                  geometry=Geometry(points, normals, curvature),
                  slopes=np.asarray(slopes, dtype=float), mass=0.6, inertia=2.5e-3,
                  gravity=np.asarray(gravity, dtype=float))  # fmt: skip
    return replace(point, wrench=-ref.object_residual(point))


# ---------------------------------------------------------------------------
# stability criterion (docs/theory/stability.rst)
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class Criterion:
    alpha: float
    beta: float
    gamma: float
    delta: float
    margin: float

    @property
    def certified(self) -> bool:
        return bool(self.margin > 0)


def criterion(D, Kp, Kd) -> Criterion:
    """α, β, γ, δ and ``m = 1 − (γ² + βγδ)/(αβ²)`` with ``D^{-1/2}`` by ``sqrtm`` and SVD norms."""
    W = np.linalg.inv(np.real(sqrtm(D)))
    P, Q = W @ Kp @ W, W @ Kd @ W
    alpha = np.linalg.eigvalsh((P + P.T) / 2).min()
    beta = np.linalg.eigvalsh((Q + Q.T) / 2).min()
    gamma = np.linalg.norm((P - P.T) / 2, 2)
    delta = np.linalg.norm((Q - Q.T) / 2, 2)
    if alpha <= 0 or beta <= 0:
        return Criterion(alpha, beta, gamma, delta, -np.inf)
    return Criterion(alpha, beta, gamma, delta,
                     1 - (gamma**2 + beta * gamma * delta) / (alpha * beta**2))  # fmt: skip


def decay_rate(D, Kp, Kd) -> float:
    """σ = −max Re λ(A) [1/s] of ``A = [[0, I], [−D⁻¹Kp, −D⁻¹Kd]]``."""
    return Linear(D=D, Kp=Kp, Kd=Kd, residual=np.zeros(D.shape[0])).decay_rate


def rel_error(a, b):
    """Largest entry of ``|a − b|`` relative to the largest entry of ``|b|``."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    return float(np.max(np.abs(a - b)) / max(np.max(np.abs(b)), 1e-300))
