"""Nonlinear time simulation of a grasp from a perturbed equilibrium
(private; re-exported by :mod:`codesign.stability`).

docs/theory/stability.rst ("Nonlinear check"). The linearisation is only a local statement;
this module integrates the full nonlinear dynamics

.. math:: D(q) q'' + C(q, q') q' = Q(q, q')

with the contact law switched as the contacts really behave:

- **separation**: no force when the overlap δn ≤ 0, and never a pulling normal
  force (``f_n ≥ 0``);
- **slip**: the tangential force is capped at ``μ f_n``; while a contact slips
  its elastic tangential displacement stops following the relative motion
  (elastic–perfectly-plastic tangential spring);
- **control**: PD + feed-forward exactly as in :mod:`codesign.model`.

The contact kinematics, the generalised force of each contact force and the
applied force (loads, gravity, the controller's torque) are the model package's
(:func:`~codesign.model.contact_kinematics`,
:func:`~codesign.model.contact_generalized_force`,
:func:`~codesign.model.applied_force`): one copy of the physics.

The tangential elastic displacement of each contact is a state ``s_i`` whose
rate, while sticking, is the relative tangential velocity of the pad-fixed and
object-fixed material points at the contact, ``t_iᵀ(v_Y − v_X)`` — the time
derivative of the model's ``δt_i(q)`` — so the simulation and the linearisation
agree to first order.

The verdict is one of :data:`VERDICTS`: ``contact lost`` or ``slipped`` when a
contact separated or slipped (the linear model no longer applies), else
``decays`` or ``grows`` by the sign of the exponential rate fitted to the
trajectory — but only when the run covered the horizon the verdict needs;
otherwise ``inconclusive``, with the reason (horizon reached against needed).

**Horizon rule.** By default the run starts exactly on the least-damped mode of
the linearisation, ``λ`` (largest ``Re λ``; its decay rate ``σ = −Re λ``), and
must last ``n_time_constants = 3`` time constants ``1/|σ|``; when that mode
oscillates, also ``n_periods = 3`` of its periods ``2π/|Im λ|`` (unless they
would take it below 1e-6 of its start). The cost limit is ``max_steps``
integrator steps (:data:`MAX_STEPS`, 4·10⁶ by default: ~17–50 s of integration;
the stiff aluminium grasp of ``studies/two_finger_trapezoid.toml``, σ = 0.18 1/s
at 1.85·10⁴ rad/s, needs 16.7 s simulated, 2.05·10⁶ steps, 9–24 s). A run that
the limit (or a given ``max_time``, or a ``t_end`` below the needed horizon)
stops short of the needed horizon is ``inconclusive``, as is one whose
integrator fails; ``contact lost`` and ``slipped`` stand on any horizon (the
event was seen).

The rate is fitted to that mode's amplitude ``|wᴴ Δz(t)|`` (``w`` its left
eigenvector), which for the linear system is exactly ``exp(Re λ t)`` —
monotone, so no envelope of an oscillating curve is needed, and a few hundred
output samples suffice however many periods the run spans (the integrator
keeps its own steps; only the samples are stored).

The integrator is SUNDIALS CVODES through CasADi (compiled right-hand side and
Jacobian, no Python call per step): Adams–Moulton with Newton iterations by
default, BDF on request, or SciPy's LSODA (a Python call per step, ~30x slower;
kept for cross-checks).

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
import scipy.linalg

from codesign._util import perp
from codesign.errors import ModelError
from codesign.model import (
    GraspModel,
    GraspPoint,
    applied_force,
    contact_generalized_force,
    contact_kinematics,
    grasp_symbols,
)

__all__ = [
    "MAX_STEPS",
    "METHODS",
    "VERDICTS",
    "SimulationResult",
    "Simulator",
    "fit_exponential_rate",
]

VERDICTS = ("decays", "grows", "contact lost", "slipped", "inconclusive")
"""Verdicts of :meth:`Simulator.run` (see :class:`SimulationResult`); ``codesign.synthesis``
adds ``not run`` and ``failed: <why>`` for a design it did not simulate."""

METHODS = ("adams", "bdf", "lsoda")
"""Integrators of :meth:`Simulator.run`: CVODES Adams–Moulton or BDF, or SciPy's LSODA."""

MAX_STEPS = 4_000_000
"""Default cost limit of :meth:`Simulator.run`: CVODES steps of the default horizon [-].

Measured (Adams, rtol 1e-9, one core): 4–12 µs per step; the trapezoid study's
three time constants take 2.05·10⁶ steps (9 s on an idle machine, 24 s beside two
busy processes), the designs of every other shipped study under 3000 steps
(under 0.2 s)."""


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
        (the linear model no longer applies); else ``inconclusive`` when the run
        stopped short of ``horizon_needed`` (cost limit, ``max_time``, a shorter
        ``t_end``, or the integrator failing) or no rate could be fitted (see
        ``reason``); else ``decays`` or ``grows`` by the sign of the fitted rate.
    rate : float
        Fitted exponential decay rate σ [1/s] (positive = decays) of the slowest
        mode the initial deviation excites: the log-linear least-squares slope of
        ``envelope``. On the default direction this is the least-damped mode, to
        compare with ``predicted_rate``.
    predicted_rate : float
        ``−max Re λ(A)`` of the linearisation [1/s], for comparison.
    perturbation : ndarray (n,)
        Initial deviation Δq from the equilibrium; the initial velocity Δq' is
        ``qd[0]`` (zero unless the run starts on a mode).
    success : bool
        Whether the integrator ran without failing (a run the cost limit stopped
        early succeeded up to ``t[-1]``).
    message : str
        The integrator's status message.
    wall_time : float
        Seconds spent integrating [s].
    envelope : ndarray (m,) or None
        Amplitude ``|wᴴ Δz(t)| / |wᴴ Δz(0)|`` [-] of the fitted mode along the
        trajectory (``w`` its left eigenvector, ``Δz = (Δq, Δq')``): exactly
        ``exp(Re λ t)`` for the linearised system, so monotone. None when not
        computed.
    fitted_eigenvalue : complex
        Eigenvalue λ of A whose mode ``rate`` was fitted to [1/s] (NaN when not
        computed).
    horizon_needed : float
        Horizon the verdict needs [s]: ``n_time_constants / |Re λ|`` of the fitted
        mode, and for an oscillating decaying mode at least ``n_periods`` periods
        ``2π/|Im λ|`` (inf for ``Re λ = 0``; NaN when not computed). The run
        reached ``t[-1]``.
    reason : str
        Why the verdict is ``inconclusive`` (horizon reached against needed and
        what stopped it); empty otherwise.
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
    envelope: np.ndarray | None = None
    fitted_eigenvalue: complex = complex("nan")
    horizon_needed: float = float("nan")
    reason: str = ""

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
    maximum of each period-long window, i.e. the envelope; with fewer than three
    whole periods in ``t`` it falls back to the raw curve, whose oscillation then
    biases the slope. :meth:`Simulator.run` avoids that by fitting a monotone
    modal amplitude (no ``period``).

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

    Raises
    ------
    ModelError
        When ``t`` and ``deviation`` are not 1-D of one length ≥ 2.
    """
    t = np.asarray(t, dtype=float)
    deviation = np.asarray(deviation, dtype=float)
    if t.ndim != 1 or deviation.shape != t.shape or t.size < 2:
        raise ModelError(
            f"fit_exponential_rate: t and deviation must be 1-D of one length >= 2, "
            f"got shapes {t.shape} and {deviation.shape}"
        )
    y = np.log(np.maximum(deviation, 1e-300))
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
        sym = grasp_symbols(m)
        q, qd, s = sym["q"], sym["qd"], ca.SX.sym("s", k)
        q_star, dims, gains, tau_star = sym["q_star"], sym["dims"], sym["gains"], sym["tau_star"]
        points, normals, curvature = sym["points"], sym["normals"], sym["curvature"]
        wrench, gravity, mass, inertia = sym["wrench"], sym["gravity"], sym["mass"], sym["inertia"]

        geo = contact_kinematics(m.kinematics, q, dims, points, normals, curvature)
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
            _, q_i = contact_generalized_force(q, f_n, f_t, n_i, x_i, geo.pad_jacobians[i])
            Q = Q + q_i

        tau = m.controller.torque(gains, q[3:], qd[3:], q_star[3:], tau_star)
        Q = Q + applied_force(m.kinematics, q, dims, wrench, gravity, mass, joint_torque=tau)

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
        max_time: float | None = None,
        max_steps: int = MAX_STEPS,
        samples: int = 2000,
        rtol: float = 1e-9,
        atol: float = 1e-13,
        rng=None,
        *,
        n_periods: float = 3.0,
        method: str = "adams",
    ) -> SimulationResult:
        """Simulate the grasp at ``point`` from a perturbed equilibrium.

        Parameters
        ----------
        point : GraspPoint
            The equilibrium (its ``tau_star`` None: the balancing feed-forward).
            Every contact must be closed there (``δn* > 0``).
        perturbation : float
            Size of the initial deviation as a fraction of the smallest contact
            overlap δn* (1 % by default): the largest first-order amplitude of any
            contact displacement (δn or δt) in the initial motion is
            ``perturbation · min δn*``. For a fixed direction the motion starts at
            rest and that amplitude is the change at ``t = 0``; on the slowest mode
            it is the amplitude of the mode's oscillation, which bounds the change
            at ``t = 0``.
        direction : {"slowest", "random"} or array_like (n,)
            ``"slowest"`` (default): start exactly on the least-damped mode of the
            linearisation, ``(Δq, Δq') = Re(c v)`` with ``v`` the eigenvector of A
            for the eigenvalue of largest real part, so no other mode is excited (to
            first order). ``"random"`` or a vector: ``Δq`` in that direction, from
            rest.
        t_end : float, optional
            Final time [s], run whatever it costs (no step limit). By default the
            needed horizon (``SimulationResult.horizon_needed``):
            ``n_time_constants / |Re λ|`` of the fitted mode (the slowest one unless
            the direction leaves it unexcited), and for a decaying oscillatory mode
            at least ``n_periods`` of its periods (but never so long that it decays
            below 1e-6 of its start), cut at ``max_time`` and by the cost limit
            ``max_steps``. A run shorter than the needed horizon — cut, or a
            ``t_end`` below it — has the verdict ``inconclusive`` (unless a contact
            opened or slipped).
        n_time_constants : float
            Needed horizon in time constants ``1/|Re λ|`` of the fitted mode.
        max_time : float, optional
            Cap of the default horizon [s] (none by default).
        max_steps : int
            Cost limit of the default horizon: integrator steps (CVODES; the run
            stops before the sample whose steps, at the rate so far, would pass
            it). Not applied to a given ``t_end`` nor to ``method="lsoda"``.
        samples : int
            Number of output samples (at least 4), evenly spaced; when they cannot
            resolve the fitted mode's oscillation their count is raised by up to
            10 % so that successive samples step through its phase (no
            stroboscopic aliasing).
        rtol, atol : float
            Integrator tolerances.
        rng : numpy.random.Generator, optional
            For ``direction="random"``.
        n_periods : float
            Least default horizon in periods ``2π/|Im λ|`` of the fitted mode when it
            oscillates and decays.
        method : {"adams", "bdf", "lsoda"}
            The integrator (:data:`METHODS`): CVODES Adams–Moulton with Newton
            iterations (default: accurate on lightly damped oscillations, the
            least-damped mode of stiff contacts), CVODES BDF (strongly damped stiff
            modes), or SciPy's LSODA (a Python call per step, ~30x slower).

        Returns
        -------
        SimulationResult
            ``rate`` is fitted to the modulus of the modal coordinate ``wᴴ Δz(t)``
            (``w`` the left eigenvector of A, ``Δz = (Δq, Δq')``) of the slowest mode
            the initial deviation excites; see :class:`SimulationResult`.

        Raises
        ------
        ModelError
            On a bad direction or option, an open contact at the equilibrium or a
            non-finite linearisation.

        Notes
        -----
        For the linearised system ``d(wᴴΔz)/dt = λ wᴴΔz`` exactly, whatever else is
        excited, so ``|wᴴΔz(t)| = |wᴴΔz(0)| e^{Re λ t}`` is a monotone envelope
        without the mode's oscillation; its log-linear least-squares slope is the
        fitted rate. A departure of the nonlinear trajectory from the linearisation
        shows as a departure of this envelope from a straight line in log scale.
        """
        _check_run_options(perturbation, t_end, n_time_constants, n_periods, max_time,
                           max_steps, samples, rtol, atol, method)  # fmt: skip
        m = self.model
        n = m.n
        eq = m.equilibrium(point)
        tau = point.tau_star if point.tau_star is not None else eq.tau_star
        dn_star = eq.contacts.dn
        if m.k and not np.all(dn_star > 0):
            raise ModelError(
                f"simulate: every contact must be closed at the equilibrium; "
                f"overlaps δn* = {dn_star.tolist()} m"
            )
        lin = m.linearize(point)
        if not np.all(np.isfinite(lin.A)):
            raise ModelError("simulate: the linearisation at the point is not finite")
        eig, left, right = scipy.linalg.eig(lin.A, left=True, right=True)
        predicted = float(-np.max(eig.real))

        # ---- initial deviation: the slowest mode, or a direction from rest ----
        slowest = _least_damped(eig)
        on_mode = isinstance(direction, str) and direction == "slowest"
        if on_mode:
            v = right[:, slowest]
            vq = v[:n]
            # phase that makes Re(Δq) as large as possible: start near a turning point
            vq_sq = vq @ vq
            v = v * np.exp(-0.5j * np.angle(vq_sq)) if abs(vq_sq) > 0 else v
            vq, vqd = v[:n], v[n:]
        elif isinstance(direction, str):
            if direction != "random":
                raise ModelError(
                    f"simulate: direction must be 'slowest', 'random' or a vector, "
                    f"got {direction!r}"
                )
            rng = np.random.default_rng(0) if rng is None else rng
            vq, vqd = rng.standard_normal(n).astype(complex), np.zeros(n, complex)
        else:
            vq = np.asarray(direction, dtype=float).reshape(-1)
            if vq.shape != (n,):
                raise ModelError(f"simulate: direction must have {n} entries, got {vq.size}")
            if not np.all(np.isfinite(vq)):
                raise ModelError("simulate: the direction must be finite")
            vq, vqd = vq.astype(complex), np.zeros(n, complex)
        if not np.any(vq) and not np.any(vqd):
            raise ModelError("simulate: the perturbation direction is zero")

        # scale so that the largest first-order amplitude of any contact displacement
        # (normal or tangential) is perturbation · min δn*
        size = perturbation * (np.min(dn_star) if m.k else 1.0)
        change = np.abs(self._contact_change(point, vq.real) +
                        1j * self._contact_change(point, vq.imag))  # fmt: skip
        slope = float(np.max(change)) if change.size else 0.0
        # a direction that moves no contact: scale the coordinates themselves
        scale = size / (slope if slope > 0 else np.max(np.abs(np.concatenate([vq, vqd]))))
        dq, dqd = scale * vq.real, scale * vqd.real
        q0 = point.q + dq
        s0 = m.contacts(point, q0).dt

        # ---- modes: coordinates y = Wᴴ Δz with Wᴴ V = I, and the ones excited ----
        norms = np.einsum("ij,ij->j", left.conj(), right)
        left = left / np.where(np.abs(norms) > 0, norms, 1.0).conj()
        y0 = np.abs(left.conj().T @ np.concatenate([dq, dqd]))
        excited = ~(y0 < _EXCITED * np.max(y0))  # NaN counts as excited
        if on_mode:  # only the slowest mode (and its conjugate), to first order
            fitted = slowest
        else:
            fitted = _least_damped(np.where(excited, eig, -np.inf))
        lam = eig[fitted]

        needed = _needed_horizon(lam, n_time_constants, n_periods)
        budget = max_steps if t_end is None else np.inf  # a given t_end runs to its end
        if t_end is None:
            t_end = needed if max_time is None else min(needed, max_time)
            cut = "" if max_time is None or max_time >= needed else f"max_time = {max_time:g} s"
        else:
            cut = f"t_end = {t_end:g} s"
        if not np.isfinite(t_end):  # Re λ = 0 and no cap: the budget alone ends the run
            t_end = 100 * 2 * np.pi / max(abs(lam), 1e-3)
            cut = f"t_end = {t_end:g} s (100 periods)"
        pars = m._inputs(point, tau_star=tau)
        par_values = [ca.DM(pars[name]) for name in self._par_names]
        z0 = np.concatenate([q0, dqd, s0])
        samples = _sample_count(t_end, samples, abs(lam.imag))
        t_eval = np.linspace(0.0, t_end, samples)
        start = time.perf_counter()
        if method == "lsoda":
            t_out, z, success, message = self._lsoda(par_values, z0, t_eval, rtol, atol)
        else:
            t_out, z, success, message, steps, stopped = self._cvodes(
                par_values, z0, t_eval, rtol, atol, method, budget
            )
            if stopped:
                cut = f"the cost limit max_steps = {max_steps:g} integrator steps ({steps} taken)"
        wall = time.perf_counter() - start
        if z.shape[0]:
            flags = self.contact_flags.map(z.shape[0])(z.T, *par_values)
            dn = np.asarray(flags[0]).T.reshape(-1, m.k)
            slip = np.asarray(flags[1]).T.reshape(-1, m.k) > 0.5
        else:
            dn, slip = np.empty((0, m.k)), np.empty((0, m.k), dtype=bool)
        q_traj, qd_traj = z[:, :n], z[:, n : 2 * n]

        # ---- rate: log-linear fit of the fitted mode's amplitude |wᴴ Δz(t)| ----
        amplitude = np.abs(np.hstack([q_traj - point.q, qd_traj]) @ left[:, fitted].conj())
        envelope = amplitude / amplitude[0] if amplitude.size and amplitude[0] > 0 else amplitude
        keep = amplitude >= _FLOOR * np.max(amplitude) if amplitude.size else amplitude > 0
        rate = fit_exponential_rate(t_out[keep], amplitude[keep]) if np.sum(keep) > 3 else np.nan
        reached = float(t_out[-1]) if t_out.size else 0.0
        horizon = (f"{reached:.4g} s simulated of the {needed:.4g} s needed "
                   f"({_rule(lam, n_time_constants, n_periods, needed)})")  # fmt: skip
        reason = ""
        if np.any(dn <= 0):
            verdict = "contact lost"
        elif np.any(slip):
            verdict = "slipped"
        elif not success:
            verdict, reason = "inconclusive", f"{horizon}: the integrator stopped: {message}"
        elif reached < needed * (1 - 1e-9):
            verdict, reason = "inconclusive", f"{horizon}: cut short by {cut or 'the run'}"
        elif not np.isfinite(rate):
            verdict, reason = "inconclusive", f"{horizon}: too few samples to fit a rate"
        else:
            verdict = "decays" if rate > 0 else "grows"
        return SimulationResult(
            t=t_out,
            q=q_traj,
            qd=qd_traj,
            dn=dn,
            slipping=slip,
            verdict=verdict,
            rate=rate,
            predicted_rate=predicted,
            perturbation=dq,
            success=success,
            message=message,
            wall_time=wall,
            envelope=envelope,
            fitted_eigenvalue=complex(lam),
            horizon_needed=needed,
            reason=reason,
        )

    def _lsoda(self, par_values, z0, t_eval, rtol, atol):
        """SciPy LSODA on ``t_eval``: ``(t, z (m, 2n + k), success, message)``."""
        from scipy.integrate import solve_ivp  # imported here: only a simulation needs it

        z_sym = ca.SX.sym("z", z0.size)
        # the point's parameters folded in: one argument per call is ~5x cheaper
        rhs = ca.Function("grasp_rhs_at_point", [z_sym], [self.rhs(z_sym, *par_values)])
        rhs_jac = ca.Function("grasp_rhs_jacobian_at_point", [z_sym],
                              [self.rhs_jacobian(z_sym, *par_values)])  # fmt: skip
        sol = solve_ivp(lambda _t, z: np.asarray(rhs(z)).ravel(), (0.0, t_eval[-1]), z0,
                        method="LSODA", t_eval=t_eval, jac=lambda _t, z: np.asarray(rhs_jac(z)),
                        rtol=rtol, atol=atol)  # fmt: skip
        return sol.t, sol.y.T, bool(sol.success), str(sol.message)

    def _cvodes(self, par_values, z0, t_eval, rtol, atol, method, max_steps):
        """CVODES (compiled, CasADi) on ``t_eval`` in chunks, within ``max_steps`` steps.

        Returns ``(t, z, success, message, steps, stopped)``. The system is
        autonomous, so one integrator over ``n`` sample steps from 0 serves every
        chunk of ``n``; the first chunk is 10 samples, then up to ``_CHUNK`` and
        no more than the steps per sample so far let the budget afford, and the
        run stops (``stopped``, the samples so far kept) when not even one more
        sample fits. A chunk that fails keeps the samples before it.
        """
        z_sym = ca.SX.sym("z", z0.size)
        dae = {"x": z_sym, "ode": self.rhs(z_sym, *par_values)}
        opts = {"abstol": atol, "reltol": rtol, "linear_multistep_method": method,
                "max_num_steps": int(min(max(max_steps, 500), 10**9)),
                "disable_internal_warnings": True}  # fmt: skip
        dt = t_eval[1] - t_eval[0]
        built: dict[int, ca.Function] = {}
        out, z, done, steps = [z0[None, :]], z0, 0, 0
        success, stopped, message = True, False, "CVODES reached the final time."
        while done < t_eval.size - 1:
            n = min(10 if done == 0 else _CHUNK, t_eval.size - 1 - done)
            if done:
                affordable = (max_steps - steps) / max(steps / done, 1e-300)
                n = next((c for c in (n, 10, 1) if c <= min(n, affordable)), 0)
            if n == 0:
                stopped = True
                message = (f"CVODES stopped at t = {t_eval[done]:.4g} s: {steps} steps, the "
                           f"next sample would pass max_steps = {max_steps:g}")  # fmt: skip
                break
            if n not in built:
                built[n] = ca.integrator("grasp", "cvodes", dae, 0.0, dt * np.arange(1, n + 1),
                                         opts)  # fmt: skip
            try:
                chunk = np.asarray(built[n](x0=z)["xf"]).T
            except RuntimeError as exc:
                lines = [line for line in str(exc).splitlines() if line.strip()]
                if "CV_TOO_MUCH_WORK" in str(exc) and np.isfinite(max_steps):
                    stopped = True  # one sample alone would take more than the budget
                    message = (f"CVODES stopped at t = {t_eval[done]:.4g} s: the next sample "
                               f"takes more than max_steps = {max_steps:g} steps")  # fmt: skip
                    steps += int(max_steps)
                    break
                success = False
                message = f"CVODES failed after t = {t_eval[done]:.4g} s: {lines[-1].strip()}"
                break
            steps += int(built[n].stats().get("nsteps", 0))
            if not np.all(np.isfinite(chunk)):
                success = False
                message = f"CVODES returned non-finite states after t = {t_eval[done]:.4g} s"
                break
            out.append(chunk)
            z, done = chunk[-1], done + n
        z_all = np.vstack(out)
        return t_eval[: z_all.shape[0]], z_all, success, message, steps, stopped

    def _contact_change(self, point: GraspPoint, v) -> np.ndarray:
        """First-order change ``∂(δn, δt)/∂q · v`` (2k,) by central differences."""
        m = self.model
        size = float(np.max(np.abs(v))) if np.size(v) else 0.0
        if size == 0:
            return np.zeros(2 * m.k)
        h = 1e-7
        u = np.asarray(v, dtype=float) / size
        c_plus, c_minus = m.contacts(point, point.q + h * u), m.contacts(point, point.q - h * u)
        change = np.concatenate([c_plus.dn - c_minus.dn, c_plus.dt - c_minus.dt])
        return size * change / (2 * h)


# a mode counts as excited when its initial modal coordinate is ≥ this × the largest one
# (well above the ~perturbation² that the nonlinearity feeds into an unexcited mode)
_EXCITED = 1e-3
_FLOOR = 1e-6  # the rate is fitted where the mode's amplitude is ≥ this × its largest
_CHUNK = 100  # output samples per CVODES call (a failure keeps the chunks before it)
_GOLDEN = (np.sqrt(5) - 1) / 2  # phase step of unresolved samples: covers the phase evenly


def _needed_horizon(lam: complex, n_time_constants: float, n_periods: float) -> float:
    """Horizon a verdict on mode ``λ`` needs [s] (the rule of :meth:`Simulator.run`)."""
    sigma = -float(np.real(lam))
    if sigma == 0:
        return np.inf
    needed = n_time_constants / abs(sigma)
    if sigma > 0 and np.imag(lam) != 0:
        periods = n_periods * 2 * np.pi / abs(np.imag(lam))
        needed = max(needed, min(periods, np.log(1 / _FLOOR) / sigma))
    return float(needed)


def _rule(lam: complex, n_time_constants: float, n_periods: float, needed: float) -> str:
    """Which part of the horizon rule set ``needed``, in words."""
    sigma = -float(np.real(lam))
    if sigma == 0:
        return "the slowest mode neither decays nor grows"
    tc = f"{n_time_constants:g} time constants 1/|σ| of the slowest mode, σ = {sigma:.4g} 1/s"
    if needed > n_time_constants / abs(sigma) * (1 + 1e-12):
        return f"{n_periods:g} periods of the slowest mode, longer than {tc}"
    return tc


def _sample_count(t_end: float, samples: int, omega: float) -> int:
    """``samples``, or up to 10 % more so that unresolved oscillations are not strobed.

    When a sample step spans more than a quarter period of ``omega`` [rad/s], the
    count is chosen whose phase step (fraction of a period) is nearest the golden
    ratio's, so that the samples cover the oscillation's phase evenly.
    """
    if not (omega > 0 and np.isfinite(t_end)):
        return samples
    counts = np.arange(samples, samples + samples // 10 + 1)
    phase = t_end / (counts - 1) * omega / (2 * np.pi)
    if phase[0] <= 0.25:
        return samples
    return int(counts[np.argmin(np.abs(phase % 1 - _GOLDEN))])


def _least_damped(eig) -> int:
    """Index of the eigenvalue of largest real part (of a conjugate pair, Im ≥ 0)."""
    eig = np.asarray(eig)
    top = np.max(eig.real)
    ties = np.flatnonzero(eig.real >= top - 1e-12 * max(abs(top), 1.0))
    return int(ties[np.argmax(eig.imag[ties])])


def _check_run_options(perturbation, t_end, n_time_constants, n_periods, max_time, max_steps,
                       samples, rtol, atol, method) -> None:  # fmt: skip
    """ModelError on a non-finite or non-positive option of :meth:`Simulator.run`."""
    positive = {"perturbation": perturbation, "n_time_constants": n_time_constants,
                "max_steps": max_steps, "rtol": rtol, "atol": atol}  # fmt: skip
    for name, value in (("t_end", t_end), ("max_time", max_time)):
        if value is not None:
            positive[name] = value
    for name, value in positive.items():
        if not (np.isscalar(value) and np.isfinite(value) and value > 0):
            raise ModelError(f"simulate: {name} must be a positive finite number, got {value!r}")
    if not (np.isscalar(n_periods) and np.isfinite(n_periods) and n_periods >= 0):
        raise ModelError(f"simulate: n_periods must be ≥ 0, got {n_periods!r}")
    if isinstance(samples, bool) or not isinstance(samples, int | np.integer) or samples < 4:
        raise ModelError(f"simulate: samples must be an integer ≥ 4, got {samples!r}")
    if method not in METHODS:
        raise ModelError(f"simulate: method must be one of {METHODS}, got {method!r}")
