"""Nonlinear time simulation of a grasp from a perturbed equilibrium
(private; re-exported by :mod:`codesign.stability`).

MODEL.md §6 ("Nonlinear check"). The linearisation is only a local statement;
this module integrates the full nonlinear dynamics

.. math:: D(q) q'' + C(q, q') q' = Q(q, q')

with the contact law switched as the contacts really behave:

- **separation**: no force when the overlap δn ≤ 0, and never a pulling normal
  force (``f_n ≥ 0``);
- **slip**: the tangential force is capped at ``μ f_n``; while a contact slips
  its elastic tangential displacement stops following the relative motion
  (elastic–perfectly-plastic tangential spring);
- **control**: PD + feed-forward exactly as in :mod:`codesign.model`.

The tangential elastic displacement of each contact is a state ``s_i`` whose
rate, while sticking, is the relative tangential velocity of the pad-fixed and
object-fixed material points at the contact, ``t_iᵀ(v_Y − v_X)`` — the time
derivative of the model's ``δt_i(q)`` — so the simulation and the linearisation
agree to first order.

The verdict reports ``decays``, ``grows``, ``contact lost`` or ``slipped``, with
the exponential rate fitted to the trajectory.

Import convention::

    import codesign as cds
    sim = cds.stability.Simulator(model)
    result = sim.run(point)
"""

from __future__ import annotations

import itertools
import time
from dataclasses import dataclass

import casadi as ca
import numpy as np
from scipy.integrate import solve_ivp

from codesign._util import cross, perp
from codesign.errors import ModelError
from codesign.model import GraspModel, GraspPoint

__all__ = ["VERDICTS", "SimulationResult", "Simulator", "fit_exponential_rate"]

VERDICTS = ("decays", "grows", "contact lost", "slipped")


@dataclass(frozen=True)
class SimulationResult:
    """Trajectory and verdict of a nonlinear simulation.

    Attributes
    ----------
    t : ndarray (m,)
        Sample times [s].
    q : ndarray (m, n)
        Configurations along the trajectory.
    qd : ndarray (m, n)
        Velocities.
    dn : ndarray (m, k)
        Contact overlaps [m].
    slipping : ndarray (m, k) of bool
        Whether each contact slipped at each sample.
    verdict : str
        One of :data:`VERDICTS`: ``contact lost`` and ``slipped`` take precedence
        (the linear model no longer applies), else ``decays`` or ``grows`` by the
        sign of the fitted rate.
    rate : float
        Fitted exponential decay rate σ [1/s] of the deviation (positive = decays).
    predicted_rate : float
        ``−max Re λ(A)`` of the linearisation [1/s], for comparison.
    perturbation : ndarray (n,)
        Initial deviation Δq from the equilibrium.
    success : bool
        Whether the integrator reached the final time.
    message : str
        The integrator's status message.
    wall_time : float
        Seconds spent integrating [s].
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    dn: np.ndarray
    slipping: np.ndarray
    verdict: str
    rate: float
    predicted_rate: float
    perturbation: np.ndarray
    success: bool
    message: str
    wall_time: float

    @property
    def contact_lost(self) -> bool:
        """True when some contact separated (δn ≤ 0) at some sample."""
        return bool(np.any(self.dn <= 0))

    @property
    def slipped(self) -> bool:
        """True when some contact slipped at some sample."""
        return bool(np.any(self.slipping))


def fit_exponential_rate(t, deviation, period=None) -> float:
    """Least-squares rate σ of ``deviation(t) ≈ C·exp(−σ t)``.

    When the dominant motion oscillates (``period`` given, [s]) the fit uses the
    maximum of each period-long window, i.e. the envelope.

    Parameters
    ----------
    t : ndarray (m,)
        Times [s], increasing.
    deviation : ndarray (m,)
        Positive size of the deviation from equilibrium.
    period : float, optional
        Period of the dominant oscillation [s].

    Returns
    -------
    float
        σ [1/s]; positive when the deviation decays.
    """
    t = np.asarray(t, dtype=float)
    y = np.log(np.maximum(np.asarray(deviation, dtype=float), 1e-300))
    if period is not None and np.isfinite(period) and period > 0:
        edges = np.arange(t[0], t[-1] + period, period)
        tt, yy = [], []
        for lo, hi in itertools.pairwise(edges):
            sel = (t >= lo) & (t < hi)
            if np.count_nonzero(sel) >= 3 and hi <= t[-1] + 1e-12:
                j = np.argmax(y[sel])
                tt.append(t[sel][j])
                yy.append(y[sel][j])
        if len(tt) >= 3:
            t, y = np.asarray(tt), np.asarray(yy)
    slope = np.polyfit(t, y, 1)[0]
    return float(-slope)


class Simulator:
    """Nonlinear simulator of a :class:`~codesign.model.GraspModel` (built once).

    Parameters
    ----------
    model : GraspModel
        The grasp model; its topology, contact law and controller are used.
    """

    def __init__(self, model: GraspModel):
        self.model = model
        self._build()

    def _build(self):
        m = self.model
        law = m.contact_law
        n, k = m.n, m.k
        q, qd, s = ca.SX.sym("q", n), ca.SX.sym("qd", n), ca.SX.sym("s", k)
        q_star = ca.SX.sym("q_star", n)
        dims = ca.SX.sym("dims", len(m.topology.dimensions))
        gains = ca.SX.sym("gains", m.controller.n_gains)
        tau_star = ca.SX.sym("tau_star", m.n_g)
        points, normals = ca.SX.sym("points", 2, k), ca.SX.sym("normals", 2, k)
        curvature = ca.SX.sym("curvature", k)
        wrench, gravity = ca.SX.sym("wrench", 3), ca.SX.sym("gravity", 2)
        mass, inertia = ca.SX.sym("mass"), ca.SX.sym("inertia")

        geo = m.contact_kinematics(q, dims, points, normals, curvature)
        dn_dot = ca.jtimes(geo.dn, q, qd)
        Q = ca.SX.zeros(n)
        s_dot, slipping = [], []
        for i in range(k):
            n_i = geo.normals[:, i]
            t_i = perp(n_i)
            x_i = geo.object_points[:, i]
            # ---- relative tangential velocity of the material points at the contact ----
            v_obj = qd[:2] + qd[2] * perp(x_i - q[:2])
            v_pad = geo.pad_jacobians[i] @ qd[3:]
            v_t = ca.dot(t_i, v_pad - v_obj)
            # ---- separation: no force without overlap, never a pulling force ----
            in_contact = geo.dn[i] > 0
            dn_pos = ca.fmax(geo.dn[i], 1e-300)
            f_n = ca.if_else(
                in_contact, ca.fmax(law.normal_force(geo.radii[i], dn_pos, dn_dot[i]), 0), 0
            )
            # ---- slip: tangential force capped at μ f_n ----
            f_t_trial = ca.if_else(
                in_contact, law.tangential_force(geo.radii[i], dn_pos, s[i], v_t), 0
            )
            cap = law.mu * f_n
            slip = ca.fabs(f_t_trial) > cap
            f_t = ca.fmin(ca.fmax(f_t_trial, -cap), cap)
            slipping.append(ca.if_else(ca.logic_and(in_contact, slip), 1, 0))
            s_dot.append(ca.if_else(ca.logic_and(in_contact, slip), 0, v_t))
            F = f_n * n_i + f_t * t_i
            Q = Q + ca.vertcat(F, cross(x_i - q[:2], F), -geo.pad_jacobians[i].T @ F)

        kp_c, kd_c = m.controller.matrices(gains, m.S)
        tau = tau_star
        if m.n_g:
            tau = tau - kp_c @ (q[3:] - q_star[3:]) - kd_c @ qd[3:]
        tau = tau + m.kinematics.gravity_force(q_g=q[3:], dims=dims, gravity=gravity)["tau_g"]
        Q = Q + ca.vertcat(wrench[:2] + mass * gravity, wrench[2], tau)

        D = m.mass_matrix(q=q, dims=dims, mass=mass, inertia=inertia)["D"]
        # Coriolis and centrifugal terms C(q, q') q' from the mass matrix
        coriolis = ca.jtimes(D @ qd, q, qd) - 0.5 * ca.gradient(ca.dot(qd, D @ qd), q)
        qdd = ca.solve(D, Q - coriolis)
        z = ca.vertcat(q, qd, s)
        z_dot = ca.vertcat(qd, qdd, ca.vertcat(*s_dot) if k else ca.SX(0, 1))
        par_names = ["q_star", "dims", "gains", "tau_star", "points", "normals", "curvature",
                     "wrench", "gravity", "mass", "inertia"]  # fmt: skip
        pars = [q_star, dims, gains, tau_star, points, normals, curvature, wrench, gravity,
                mass, inertia]  # fmt: skip
        self._par_names = par_names
        self.rhs = ca.Function("grasp_rhs", [z, *pars], [z_dot], ["z", *par_names], ["z_dot"])
        self.rhs_jacobian = ca.Function(
            "grasp_rhs_jacobian",
            [z, *pars],
            [ca.jacobian(z_dot, z)],
            ["z", *par_names],
            ["jac"],
        )
        self.contact_flags = ca.Function(
            "contact_flags",
            [z, *pars],
            [geo.dn, ca.vertcat(*slipping) if k else ca.SX(0, 1)],
            ["z", *par_names],
            ["dn", "slipping"],
        )

    def run(
        self,
        point: GraspPoint,
        perturbation: float = 0.01,
        direction="slowest",
        t_end: float | None = None,
        n_time_constants: float = 3.0,
        max_time: float = 5.0,
        max_cycles: float = 2000.0,
        samples: int = 2000,
        rtol: float = 1e-9,
        atol: float = 1e-13,
        rng=None,
    ) -> SimulationResult:
        """Simulate the grasp at ``point`` from a perturbed equilibrium.

        Parameters
        ----------
        point : GraspPoint
            The equilibrium (its ``tau_star`` None: the balancing feed-forward).
        perturbation : float
            Size of the initial deviation as a fraction of the smallest contact
            overlap δn* (1 % by default): the largest change of any contact
            displacement (δn or δt) at ``t = 0`` is ``perturbation · min δn*`` to
            first order.
        direction : {"slowest", "random"} or array_like (n,)
            Direction of Δq: the configuration part of the slowest (dominant)
            eigenvector of A, a random direction, or a given vector.
        t_end : float, optional
            Final time [s]; by default ``n_time_constants / |max Re λ(A)|``, capped at
            ``max_time`` and at ``max_cycles`` periods of the fastest mode (stiff
            metal contacts oscillate at ~10⁵ rad/s: without the cap a lightly damped
            grasp would take hours to integrate; the fitted rate then covers a
            shorter window).
        samples : int
            Number of output samples.
        rtol, atol : float
            Integrator tolerances.
        rng : numpy.random.Generator, optional
            For ``direction="random"``.
        """
        m = self.model
        lin = m.linearize(point)
        eig, vec = np.linalg.eig(lin.A)
        dominant = int(np.argmax(eig.real))
        lam = eig[dominant]
        predicted = float(-lam.real)
        eq = m.equilibrium(point)
        tau = point.tau_star if point.tau_star is not None else eq.tau_star

        if isinstance(direction, str):
            if direction == "slowest":
                v = vec[: m.n, dominant]
                v = (v * np.exp(-1j * np.angle(v[np.argmax(np.abs(v))]))).real
            elif direction == "random":
                rng = np.random.default_rng(0) if rng is None else rng
                v = rng.standard_normal(m.n)
            else:
                raise ModelError(
                    f"simulate: direction must be 'slowest', 'random' or a vector, "
                    f"got {direction!r}"
                )
        else:
            v = np.asarray(direction, dtype=float).reshape(-1)
            if v.shape != (m.n,):
                raise ModelError(f"simulate: direction must have {m.n} entries")
        if not np.any(v):
            raise ModelError("simulate: the perturbation direction is zero")

        # scale so the largest first-order change of any contact displacement (normal
        # or tangential) is perturbation · min δn*
        dn_star = eq.contacts.dn
        h = 1e-7 / max(np.max(np.abs(v)), 1e-300)
        c_plus, c_minus = m.contacts(point, point.q + h * v), m.contacts(point, point.q - h * v)
        change = np.concatenate([c_plus.dn - c_minus.dn, c_plus.dt - c_minus.dt])
        slope = np.max(np.abs(change)) / (2 * h)
        scale = perturbation * np.min(dn_star) / slope if slope > 0 else perturbation
        dq = scale * v
        q0 = point.q + dq
        s0 = m.contacts(point, q0).dt

        if t_end is None:
            fastest = float(np.max(np.abs(eig)))  # [rad/s]: sets the integrator's step
            t_end = min(n_time_constants / max(abs(lam.real), 1e-12), max_time,
                        max_cycles * 2 * np.pi / max(fastest, 1e-12))  # fmt: skip
        pars = m._inputs(point, tau_star=tau)
        par_values = [np.asarray(ca.DM(pars[name])) for name in self._par_names]

        def f(_t, z):
            return np.asarray(self.rhs(z, *par_values)).ravel()

        def jac(_t, z):
            return np.asarray(self.rhs_jacobian(z, *par_values))

        z0 = np.concatenate([q0, np.zeros(m.n), s0])
        t_eval = np.linspace(0.0, t_end, samples)
        start = time.perf_counter()
        sol = solve_ivp(f, (0.0, t_end), z0, method="LSODA", t_eval=t_eval, jac=jac,
                        rtol=rtol, atol=atol)  # fmt: skip
        wall = time.perf_counter() - start
        z = sol.y.T
        dn = np.empty((z.shape[0], m.k))
        slip = np.empty((z.shape[0], m.k), dtype=bool)
        for j, zj in enumerate(z):
            out = self.contact_flags(zj, *par_values)
            dn[j] = np.asarray(out[0]).ravel()
            slip[j] = np.asarray(out[1]).ravel() > 0.5
        q_traj, qd_traj = z[:, : m.n], z[:, m.n : 2 * m.n]
        omega = max(abs(lam), 1e-12)
        deviation = np.sqrt(
            np.sum((q_traj - point.q) ** 2, axis=1) + np.sum((qd_traj / omega) ** 2, axis=1)
        )
        period = 2 * np.pi / abs(lam.imag) if abs(lam.imag) > 1e-9 * omega else None
        rate = fit_exponential_rate(sol.t, deviation, period) if sol.t.size > 3 else np.nan
        if np.any(dn <= 0):
            verdict = "contact lost"
        elif np.any(slip):
            verdict = "slipped"
        else:
            verdict = "decays" if rate > 0 else "grows"
        return SimulationResult(
            t=sol.t,
            q=q_traj,
            qd=qd_traj,
            dn=dn,
            slipping=slip,
            verdict=verdict,
            rate=rate,
            predicted_rate=predicted,
            perturbation=dq,
            success=bool(sol.success),
            message=str(sol.message),
            wall_time=wall,
        )
