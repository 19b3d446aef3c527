"""The co-design NLP: gripper dimensions, configuration and PD gains for one grasp.

MODEL.md §§6–7 (step 3 of Algorithm 6.1). For one combination of contact points
on the object, IPOPT searches over the gripper's design dimensions, its joint
configuration ``q_g``, the controller gains and the contact penetrations ``δn``
and loading slopes ``c`` so that the pads sit where the contact model puts them,
the object is in equilibrium, the contacts are inside their friction cones and
force bounds, the feed-forward torques are within the actuator limits, no link
crosses the object, and the linearised grasp is stable — by the seeds' criterion
(``stability="criterion"``) or by a Lyapunov certificate of a decay rate
(``stability="exact"``).

The NLP is built **once** per (model, options). Everything that changes between
combinations — contact geometry, object pose and mass, loads, the object outline
for the clearance test — is a parameter; dimension cells, fixed dimensions
(Algorithm 6.2), fixed gains and the staged mode (penetrations fixed by the force
stage) are variable bounds given at solve time. Every success is re-verified
numerically from the model (equilibrium residual, eigenvalues of A, the numeric
criterion), never from the NLP's own expressions.

Import convention::

    import codesign as cds
    nlp = cds.nlp.build_nlp(problem, cds.nlp.NLPOptions())
    result = nlp.solve(combination, cell_lower, cell_upper)
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from codesign.errors import ModelError
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.stability import criterion, criterion_constraints, lyapunov_constraints

__all__ = [
    "OBJECTIVES",
    "STABILITY_MODES",
    "CodesignNLP",
    "CodesignResult",
    "Combination",
    "GainsNLP",
    "GainsResult",
    "GraspProblem",
    "NLPOptions",
    "build_nlp",
    "estimate_omega0",
    "verify",
]

STABILITY_MODES = ("criterion", "exact", "none")
OBJECTIVES = ("forces", "max_margin", "min_size", "min_torque", "min_gains")


@dataclass(frozen=True)
class GraspProblem:
    """Physics of a co-design problem (no solver settings).

    Parameters
    ----------
    model : GraspModel
        Topology, contact law and controller structure.
    f_min, f_max : float
        Least normal and greatest total contact force per contact [N].
    friction_margin : float
        Fraction of Walton's friction bound on the loading slope that may be used,
        in (0, 1]; keeps the pads off the cone's edge.
    gain_lower, gain_upper : array_like (n_gains,)
        Finite bounds of the controller gains (see ``model.controller.gain_names``).
        Finite bounds are required: a margin-maximising search otherwise runs to
        locked joints, where eigenvalues are rounding noise.
    torque_limits : array_like (n_g,), optional
        Actuator limits on the feed-forward torques [N·m or N]; default the
        topology's.
    clearance : float
        Least distance between the links and the object [m] (0 = links may touch).
    outline_samples : int
        Number of object boundary points used by the clearance test.
    link_samples : int
        Points per link tested for clearance.
    """

    model: GraspModel
    f_min: float
    f_max: float
    gain_lower: np.ndarray
    gain_upper: np.ndarray
    friction_margin: float = 0.9
    torque_limits: np.ndarray | None = None
    clearance: float = 0.0
    outline_samples: int = 32
    link_samples: int = 9

    def __post_init__(self):
        n_gains = self.model.controller.n_gains
        lo = np.array(self.gain_lower, dtype=float, ndmin=1).reshape(-1)
        hi = np.array(self.gain_upper, dtype=float, ndmin=1).reshape(-1)
        if lo.size != n_gains or hi.size != n_gains:
            raise ModelError(
                f"GraspProblem: gain bounds need {n_gains} entries"
                f" {self.model.controller.gain_names}"
                f", got {lo.size} and {hi.size}"
            )
        if not (np.all(np.isfinite(lo)) and np.all(np.isfinite(hi))) or np.any(lo > hi):
            raise ModelError(
                f"GraspProblem: gain bounds must be finite with lower <= upper, got {lo}, {hi}"
            )
        object.__setattr__(self, "gain_lower", lo)
        object.__setattr__(self, "gain_upper", hi)
        if not self.f_min > 0:
            raise ModelError(f"GraspProblem: f_min must be > 0 [N], got {self.f_min}")
        if not self.f_max > 0:
            raise ModelError(f"GraspProblem: f_max must be > 0 [N], got {self.f_max}")
        if not 0 < self.friction_margin <= 1:
            raise ModelError(
                f"GraspProblem: friction_margin must be in (0, 1], got {self.friction_margin}"
            )
        if self.clearance < 0:
            raise ModelError(f"GraspProblem: clearance must be >= 0 [m], got {self.clearance}")
        torque = (
            self.model.topology.torque_limits
            if self.torque_limits is None
            else np.array(self.torque_limits, dtype=float, ndmin=1)
        )
        if torque.shape != (self.model.n_g,) or np.any(torque <= 0):
            raise ModelError(f"GraspProblem: torque_limits must be {self.model.n_g} values > 0")
        object.__setattr__(self, "torque_limits", torque)

    @property
    def slope_max(self) -> float:
        """Greatest |c| allowed: the friction margin times Walton's bound [-]."""
        return self.friction_margin * float(self.model.contact_law.slope_bound())


@dataclass(frozen=True)
class NLPOptions:
    """Solver-side choices of the co-design NLP.

    Parameters
    ----------
    stability : {"criterion", "exact"}
        ``criterion``: the seeds' sufficient inequality in non-dimensional form with
        margin ≥ ``margin_min``; ``exact``: a Lyapunov certificate of decay rate
        ≥ ``sigma_min``.
    objective : {"forces", "max_margin", "min_size", "min_torque", "min_gains"}
        ``forces``: Σ|F_i|² (the seeds'); ``max_margin``: maximise the criterion's
        margin (or the certified decay rate in exact mode); ``min_size``: Σ dims²;
        ``min_torque``: Σ τ*²; ``min_gains``: Σ (gain / gain bound)².
    margin_min : float
        Least criterion margin m [-] (criterion mode).
    sigma_min : float
        Least certified decay rate [1/s] (exact mode).
    omega0 : float
        Time scale of the non-dimensional stability encoding [rad/s]; see
        :func:`estimate_omega0`.
    smoothing : float
        Sharpness of the smooth maximum in the clearance test [1/m]; the test is
        conservative by ``log(outline_samples)/smoothing``.
    ipopt : tuple of (str, value)
        IPOPT options passed verbatim (without the ``ipopt.`` prefix).
    verify_tol : float
        Relative tolerance of the numeric re-verification.
    kappa : float
        Conditioning bound of the Lyapunov certificate (exact mode), see
        :func:`codesign.stability.lyapunov_constraints`.
    omega0_exact : float
        Time scale of the exact mode's gains stage [rad/s]: choose it near the
        decay rates to certify (the slow modes), not near the contact frequencies.

    Notes
    -----
    Exact mode is staged: the co-design NLP finds dimensions, configuration and
    forces (equilibrium, cones, limits, clearance), then :class:`GainsNLP` finds
    gains with a Lyapunov certificate of decay rate ≥ ``sigma_min``. Putting the
    free Lyapunov certificate (a 2n×2n LMI) into the co-design NLP itself did not
    converge reliably on stiff contact systems (frequencies spanning three
    decades), so it is not offered.
    """

    stability: str = "criterion"
    objective: str = "forces"
    margin_min: float = 1e-3
    sigma_min: float = 0.0
    omega0: float = 1.0
    smoothing: float = 2000.0
    ipopt: tuple = field(default_factory=tuple)
    verify_tol: float = 1e-6
    kappa: float = 100.0
    omega0_exact: float = 30.0

    def __post_init__(self):
        if self.stability not in STABILITY_MODES:
            raise ModelError(
                f"NLPOptions: stability must be one of {STABILITY_MODES}, got {self.stability!r}"
            )
        if self.objective not in OBJECTIVES:
            raise ModelError(
                f"NLPOptions: objective must be one of {OBJECTIVES}, got {self.objective!r}"
            )
        if not 0 <= self.margin_min < 1:
            raise ModelError(f"NLPOptions: margin_min must be in [0, 1), got {self.margin_min}")
        if self.sigma_min < 0:
            raise ModelError(f"NLPOptions: sigma_min must be >= 0 [1/s], got {self.sigma_min}")
        for name in ("omega0", "omega0_exact", "kappa"):
            if not getattr(self, name) > 0:
                raise ModelError(f"NLPOptions: {name} must be > 0, got {getattr(self, name)}")
        object.__setattr__(self, "ipopt", tuple((str(k), v) for k, v in dict(self.ipopt).items()))


@dataclass(frozen=True)
class Combination:
    """One combination of contacts and the loads of the grasp, all numeric.

    Parameters
    ----------
    geometry : ContactGeometry
        Contact points, outward normals and curvature on the object (body frame).
    pose : array_like (3,)
        Object pose (dx, dy, θ) [m, m, rad].
    mass, inertia : float
        Object mass [kg] and inertia about its centre of mass [kg·m²].
    outline_points, outline_normals : array_like (N, 2)
        Object boundary samples and outward normals (body frame) for the clearance
        test; N must equal the problem's ``outline_samples``.
    wrench : array_like (3,)
        External force [N] and moment [N·m] on the object.
    gravity : array_like (2,)
        Gravitational acceleration [m/s²].
    dn : array_like (k,)
        Initial (staged: fixed) penetrations [m], e.g. from the force stage.
    slopes : array_like (k,)
        Initial (staged: fixed) loading slopes [-].
    """

    geometry: ContactGeometry
    pose: np.ndarray
    mass: float
    inertia: float
    outline_points: np.ndarray
    outline_normals: np.ndarray
    dn: np.ndarray
    slopes: np.ndarray
    wrench: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self):
        for name in (
            "pose",
            "outline_points",
            "outline_normals",
            "dn",
            "slopes",
            "wrench",
            "gravity",
        ):
            object.__setattr__(self, name, np.asarray(getattr(self, name), dtype=float))
        if np.any(self.dn <= 0):
            raise ModelError(f"Combination: penetrations dn must be > 0 [m], got {self.dn}")


@dataclass(frozen=True)
class CodesignResult:
    """Outcome of one co-design solve, re-verified from the model.

    Attributes
    ----------
    success : bool
        IPOPT converged *and* the numeric re-verification passed.
    status : str
        IPOPT's return status (e.g. ``Solve_Succeeded``,
        ``Infeasible_Problem_Detected``), or ``Verification_Failed``.
    message : str
        Why a solve is not a success (empty when it is).
    iterations : int
        IPOPT iterations.
    solve_time : float
        Wall time of the solve [s].
    objective : float
        Objective value at the returned point.
    dims : ndarray (n_dims,)
        Design dimensions [m].
    q_g : ndarray (n_g,)
        Joint configuration [rad or m].
    gains : ndarray (n_gains,)
        Controller gains.
    dn, slopes : ndarray (k,)
        Penetrations [m] and loading slopes [-].
    f_n, f_t : ndarray (k,)
        Normal and tangential contact forces [N].
    forces : ndarray (k, 2)
        Contact forces on the object (world) [N].
    tau_star : ndarray (n_g,)
        Feed-forward torques [N·m or N].
    alpha, beta, gamma, delta, margin : float
        Numeric criterion quantities of the linearisation (MODEL.md §6).
    certified : bool
        The numeric criterion certifies the grasp.
    decay_rate : float
        −max Re λ(A) [1/s] from the model's eigenvalues.
    residual : float
        Largest equilibrium residual |Q(q*, 0)| [N or N·m].
    point : GraspPoint or None
        The grasp as a model input (for maps, plots and simulation).
    """

    success: bool
    status: str
    message: str
    iterations: int
    solve_time: float
    objective: float
    dims: np.ndarray
    q_g: np.ndarray
    gains: np.ndarray
    dn: np.ndarray
    slopes: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    forces: np.ndarray
    tau_star: np.ndarray
    alpha: float
    beta: float
    gamma: float
    delta: float
    margin: float
    certified: bool
    decay_rate: float
    residual: float
    point: GraspPoint | None = None


def estimate_omega0(model: GraspModel, point: GraspPoint) -> float:
    """A time scale [rad/s] for the stability encoding: √λmax(D⁻¹ Kp_s) at a grasp."""
    lin = model.linearize(point)
    ks = (lin.Kp + lin.Kp.T) / 2
    lam = np.linalg.eigvals(np.linalg.solve(lin.D, ks)).real
    return float(math.sqrt(max(np.max(lam), 1e-12)))


def verify(problem: GraspProblem, options: NLPOptions, point: GraspPoint, tau_star=None):
    """Numeric re-check of a grasp from the model alone.

    Returns
    -------
    tuple
        ``(ok, message, linearization, criterion, contacts, tau_star, residual)``.
    """
    model = problem.model
    eq = model.equilibrium(point)
    tau = eq.tau_star if tau_star is None else tau_star
    lin = model.linearize(replace(point, tau_star=tau))
    crit = criterion(lin.D, lin.Kp, lin.Kd)
    sigma = lin.decay_rate
    contacts = eq.contacts
    residual = float(np.max(np.abs(lin.residual))) if lin.residual.size else 0.0
    scale = max(1.0, float(np.max(np.abs(contacts.forces)))) if contacts.forces.size else 1.0
    tol = options.verify_tol
    problems = []
    if residual > 1e3 * tol * scale:
        problems.append(f"equilibrium residual {residual:.3g}")
    if np.any(contacts.dn <= 0):
        problems.append(f"contact lost (dn = {contacts.dn})")
    if np.any(contacts.f_n < problem.f_min * (1 - 1e3 * tol)):
        problems.append(f"f_n below f_min ({contacts.f_n})")
    if np.any(np.hypot(contacts.f_n, contacts.f_t) > problem.f_max * (1 + 1e3 * tol)):
        problems.append("contact force above f_max")
    if np.any(np.abs(contacts.f_t) > model.contact_law.mu * contacts.f_n * (1 + tol)):
        problems.append("outside the friction cone")
    if model.n_g and np.any(np.abs(tau) > problem.torque_limits * (1 + 1e3 * tol)):
        problems.append(f"feed-forward torque {tau} beyond the limits")
    if not sigma > 0 and options.stability != "none":
        problems.append(f"not stable: decay rate {sigma:.3g} 1/s")
    if options.stability == "none":
        pass
    elif options.stability == "criterion":
        if not bool(crit.certified):
            problems.append("the numeric criterion does not certify the grasp")
        elif float(crit.margin) < options.margin_min * (1 - 1e-3) - tol:
            problems.append(f"margin {float(crit.margin):.3g} below margin_min")
    elif sigma < options.sigma_min * (1 - 1e-3) - tol:
        problems.append(f"decay rate {sigma:.3g} below sigma_min {options.sigma_min}")
    return not problems, "; ".join(problems), lin, crit, contacts, tau, residual


class CodesignNLP:
    """The co-design NLP, built once; :meth:`solve` many times.

    Use :func:`build_nlp` to create it.
    """

    def __init__(self, problem: GraspProblem, options: NLPOptions):
        self.problem = problem
        self.options = options
        self._build()

    # ------------------------------------------------------------------
    def _build(self):
        prob, opt = self.problem, self.options
        model = prob.model
        topo = model.topology
        k, n_g, nd, ng = model.k, model.n_g, topo.n_dims, model.controller.n_gains
        nb = prob.outline_samples
        SX = ca.SX

        # ---- decision variables (scaled so that all are O(1)) ----
        self._dn_scale = 1e-3  # [m]
        self._gain_scale = np.maximum(
            np.maximum(np.abs(prob.gain_lower), np.abs(prob.gain_upper)), 1e-12
        )
        dims = SX.sym("dims", nd)  # design dimensions [m]
        q_g = SX.sym("q_g", n_g)  # joint configuration [rad or m]
        gains_hat = SX.sym("gains_hat", ng)  # gains / gain scale [-]
        dn_hat = SX.sym("dn_hat", k)  # penetrations / 1 mm [-]
        slopes = SX.sym("slopes", k)  # loading slopes c [-]
        gains = gains_hat * self._gain_scale
        dn = dn_hat * self._dn_scale

        # ---- parameters (one combination and its loads) ----
        points = SX.sym("points", 2, k)  # contact points, body frame [m]
        normals = SX.sym("normals", 2, k)  # outward normals, body frame
        curvature = SX.sym("curvature", k)  # [1/m]
        pose = SX.sym("pose", 3)  # object pose [m, m, rad]
        mass, inertia = SX.sym("mass"), SX.sym("inertia")
        wrench, gravity = SX.sym("wrench", 3), SX.sym("gravity", 2)
        outline_p = SX.sym("outline_points", 2, nb)
        outline_n = SX.sym("outline_normals", 2, nb)
        p = ca.vertcat(
            ca.vec(points), ca.vec(normals), curvature, pose, mass, inertia, wrench, gravity,
            ca.vec(outline_p), ca.vec(outline_n),
        )  # fmt: skip

        q_star = ca.vertcat(pose, q_g)
        c, s = ca.cos(pose[2]), ca.sin(pose[2])
        rot = ca.vertcat(ca.horzcat(c, -s), ca.horzcat(s, c))
        geo = {"points": points, "normals": normals, "curvature": curvature}
        fk = model.kinematics.forward(q_g=q_g, dims=dims)
        state = model.contact_state(
            q=q_star, qd=SX.zeros(model.n), q_star=q_star, dims=dims, slopes=slopes, **geo
        )
        eq = model.equilibrium_function(
            q_star=q_star,
            dims=dims,
            slopes=slopes,
            wrench=wrench,
            gravity=gravity,
            mass=mass,
            **geo,
        )
        lin = model.linearization(
            q_star=q_star, dims=dims, gains=gains, slopes=slopes, tau_star=eq["tau_star"],
            wrench=wrench, gravity=gravity, mass=mass, inertia=inertia, **geo,
        )  # fmt: skip
        f_n, f_t = state["f_n"], state["f_t"]

        g, lbg, ubg, g_names = [], [], [], []

        def add(expr, lo, hi, name):
            expr = ca.vec(expr)
            g.append(expr)
            lbg.extend(np.broadcast_to(lo, (expr.numel(),)).tolist())
            ubg.extend(np.broadcast_to(hi, (expr.numel(),)).tolist())
            g_names.extend(f"{name}[{i}]" for i in range(expr.numel()))

        # ---- constraints ----
        for i in range(k):
            p_w = pose[:2] + rot @ points[:, i]
            nu_w = rot @ normals[:, i]
            target = p_w + (fk["pad_radii"][i] - dn[i]) * nu_w
            add(
                (fk["pad_centres"][:, i] - target) / self._dn_scale, 0, 0, f"closure{i}"
            )  # pad centre where the contact model puts it
        force_scale = max(prob.f_max, 1.0)
        add(
            eq["object_residual"] / force_scale, 0, 0, "equilibrium"
        )  # object force and moment balance
        add((f_n - prob.f_min) / force_scale, 0, math.inf, "f_min")  # least normal force
        add(
            (f_n**2 + f_t**2) / force_scale**2,
            -math.inf,
            1.0 * (prob.f_max / force_scale) ** 2,
            "f_max",
        )  # greatest contact force
        if n_g:
            add(
                eq["tau_star"] / prob.torque_limits, -1, 1, "torque"
            )  # actuator limits on the feed-forward torque
        if topo.links:
            self._add_clearance(
                add, fk, pose, rot, outline_p, outline_n
            )  # no link crossing the object

        # ---- stability ----
        D, Kp, Kd = lin["D"], lin["Kp"], lin["Kd"]
        if opt.stability == "criterion":
            block = criterion_constraints(D, Kp, Kd, opt.omega0, opt.margin_min)
            stab_objective = -block.margin
        elif opt.stability == "none":
            block = _EmptyBlock()
            stab_objective = SX(0)
        else:
            # exact mode is staged: this NLP finds geometry and forces, then
            # GainsNLP certifies the decay rate with a Lyapunov block (see solve)
            block = _EmptyBlock()
            stab_objective = SX(0)
        self._block = block
        self._gains_nlp = None
        if opt.stability == "exact":
            self._gains_nlp = GainsNLP(
                model, prob.gain_lower, prob.gain_upper, "exact", opt.omega0_exact,
                objective="min_gains" if opt.objective == "min_gains" else "max",
                sigma_min=opt.sigma_min, kappa=opt.kappa,
            )  # fmt: skip

        # ---- objective ----
        if opt.objective == "forces":
            J = ca.sumsqr(ca.vertcat(f_n, f_t)) / (k * prob.f_min**2)  # Σ|F_i|² (the seeds'), O(1)
        elif opt.objective == "max_margin":
            J = stab_objective
        elif opt.objective == "min_size":
            J = ca.sumsqr(dims)
        elif opt.objective == "min_torque":
            J = ca.sumsqr(eq["tau_star"] / prob.torque_limits) if n_g else SX(0)
        else:
            J = ca.sumsqr(gains_hat)

        x_own = ca.vertcat(dims, q_g, gains_hat, dn_hat, slopes)
        self._n_own = x_own.numel()
        self._slices = {
            "dims": slice(0, nd),
            "q_g": slice(nd, nd + n_g),
            "gains": slice(nd + n_g, nd + n_g + ng),
            "dn": slice(nd + n_g + ng, nd + n_g + ng + k),
            "slopes": slice(nd + n_g + ng + k, nd + n_g + ng + 2 * k),
        }
        x = ca.vertcat(x_own, block.x)
        g_all = ca.vertcat(*g, block.g)
        self._lbg = np.concatenate([np.asarray(lbg, dtype=float), block.lbg])
        self._ubg = np.concatenate([np.asarray(ubg, dtype=float), block.ubg])
        self.g_names = tuple(g_names) + block.g_names
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": 500, "tol": 1e-8,
                 "hessian_approximation": "limited-memory"}  # fmt: skip
        ipopt.update(dict(opt.ipopt))
        solver_options = {"ipopt": ipopt, "print_time": False, "error_on_fail": False}
        self.solver = ca.nlpsol(
            "codesign", "ipopt", {"x": x, "p": p, "f": J, "g": g_all}, solver_options
        )
        self.n_x, self.n_p = x.numel(), p.numel()
        self._p_layout = (
            points,
            normals,
            curvature,
            pose,
            mass,
            inertia,
            wrench,
            gravity,
            outline_p,
            outline_n,
        )

    def _add_clearance(self, add, fk, pose, rot, outline_p, outline_n):
        """Smooth, conservative clearance of sampled link points from the object."""
        prob, beta = self.problem, self.options.smoothing
        nb = prob.outline_samples
        b_w = ca.repmat(pose[:2], 1, nb) + rot @ outline_p
        n_w = rot @ outline_n
        offset = math.log(nb) / beta  # LSE − log(N)/β ≤ max: conservative
        start, end = fk["link_start"], fk["link_end"]
        for j in range(start.shape[1]):
            for t in np.linspace(0.0, 1.0, prob.link_samples):
                z = (1 - t) * start[:, j] + t * end[:, j]
                h = ca.sum1(
                    n_w * (ca.repmat(z, 1, nb) - b_w)
                ).T  # signed distances to the support lines
                smooth_max = ca.logsumexp(beta * h) / beta - offset
                add(smooth_max - prob.clearance, 0, math.inf, f"clearance_link{j}")

    # ------------------------------------------------------------------
    def parameters(self, comb: Combination) -> np.ndarray:
        """The parameter vector of a combination."""
        k, nb = self.problem.model.k, self.problem.outline_samples
        if comb.geometry.k != k:
            raise ModelError(
                f"CodesignNLP: the topology has {k} pads, the combination {comb.geometry.k}"
            )
        if comb.outline_points.shape != (nb, 2) or comb.outline_normals.shape != (nb, 2):
            raise ModelError(f"CodesignNLP: the outline must have {nb} points and normals (N, 2)")
        return np.concatenate([
            comb.geometry.points.T.ravel(order="F"), comb.geometry.normals.T.ravel(order="F"),
            comb.geometry.curvature, comb.pose, [comb.mass, comb.inertia], comb.wrench,
            comb.gravity, comb.outline_points.T.ravel(order="F"),
            comb.outline_normals.T.ravel(order="F"),
        ])  # fmt: skip

    def solve(
        self,
        comb: Combination,
        dims_lower=None,
        dims_upper=None,
        *,
        dims0=None,
        q_g0=None,
        gains0=None,
        fixed_gains=None,
        staged: bool = False,
    ) -> CodesignResult:
        """Solve for one combination within one cell of the dimension space.

        Parameters
        ----------
        comb : Combination
            Contacts, object and loads; its ``dn``/``slopes`` are the initial guess
            (fixed when ``staged``).
        dims_lower, dims_upper : array_like (n_dims,), optional
            The cell [m]; default the topology's bounds. Equal bounds fix a dimension
            (Algorithm 6.2 with a given gripper).
        dims0, q_g0, gains0 : array_like, optional
            Initial guess (default: cell centre, the topology's nominal joints,
            mid-range gains).
        fixed_gains : array_like (n_gains,), optional
            Gains to hold fixed (entries NaN stay free).
        staged : bool
            Fix penetrations and slopes at the force stage's values.
        """
        prob, model = self.problem, self.problem.model
        topo = model.topology
        lo = topo.dimension_lower if dims_lower is None else np.asarray(dims_lower, dtype=float)
        hi = topo.dimension_upper if dims_upper is None else np.asarray(dims_upper, dtype=float)
        if lo.shape != (topo.n_dims,) or hi.shape != (topo.n_dims,) or np.any(lo > hi):
            raise ModelError(
                "CodesignNLP.solve: dimension bounds must be n_dims values with lower <= upper"
            )
        sl = self._slices
        lbx = np.full(self.n_x, -np.inf)
        ubx = np.full(self.n_x, np.inf)
        x0 = np.zeros(self.n_x)
        lbx[sl["dims"]], ubx[sl["dims"]] = lo, hi
        d0 = np.clip(topo.dimension_nominal if dims0 is None else np.asarray(dims0, float), lo, hi)
        x0[sl["dims"]] = d0
        lbx[sl["q_g"]], ubx[sl["q_g"]] = topo.joint_lower, topo.joint_upper
        qg0 = np.asarray(topo.q_nominal if q_g0 is None else q_g0, dtype=float)
        x0[sl["q_g"]] = np.clip(qg0, topo.joint_lower, topo.joint_upper)
        g_lo, g_hi = prob.gain_lower / self._gain_scale, prob.gain_upper / self._gain_scale
        if fixed_gains is not None:
            fixed = np.asarray(fixed_gains, dtype=float) / self._gain_scale
            mask = np.isfinite(fixed)
            g_lo, g_hi = np.where(mask, fixed, g_lo), np.where(mask, fixed, g_hi)
        lbx[sl["gains"]], ubx[sl["gains"]] = g_lo, g_hi
        gain_guess = (
            0.5 * (g_lo + g_hi) if gains0 is None else np.asarray(gains0) / self._gain_scale
        )
        x0[sl["gains"]] = np.clip(gain_guess, g_lo, g_hi)
        dn_hat0 = comb.dn / self._dn_scale
        x0[sl["dn"]], x0[sl["slopes"]] = dn_hat0, comb.slopes
        if staged:
            lbx[sl["dn"]] = ubx[sl["dn"]] = dn_hat0
            lbx[sl["slopes"]] = ubx[sl["slopes"]] = comb.slopes
        else:
            lbx[sl["dn"]], ubx[sl["dn"]] = 1e-4, np.inf  # δn ≥ 0.1 µm keeps √δn real
            lbx[sl["slopes"]], ubx[sl["slopes"]] = (
                -prob.slope_max,
                prob.slope_max,
            )  # friction and slope bounds
        blk = slice(self._n_own, self.n_x)
        lbx[blk], ubx[blk] = self._block.lbx, self._block.ubx
        # warm start of the stability slacks from the numeric linearisation at x0
        point0 = self._point(comb, x0)
        try:
            lin0 = model.linearize(point0)
            x0[blk] = self._block.initial_guess(lin0.D, lin0.Kp, lin0.Kd)
        except (RuntimeError, ValueError, np.linalg.LinAlgError):
            x0[blk] = self._block.x0
        x0 = np.clip(x0, lbx, ubx)

        start = time.perf_counter()
        sol = self.solver(
            x0=x0, p=self.parameters(comb), lbx=lbx, ubx=ubx, lbg=self._lbg, ubg=self._ubg
        )
        elapsed = time.perf_counter() - start
        stats = self.solver.stats()
        status = str(stats.get("return_status", "unknown"))
        iterations = int(stats.get("iter_count", -1))
        x = np.asarray(sol["x"]).ravel()
        converged = bool(stats.get("success", False))
        if converged and self._gains_nlp is not None:
            # exact mode, second stage: gains with a Lyapunov certificate of σ ≥ σ_min
            point = self._point(comb, x)
            lin0 = model.linearize(replace(point, gains=np.zeros(model.controller.n_gains)))
            gres = self._gains_nlp.solve(lin0.D, lin0.Kp, lin0.Kd, fixed_gains=fixed_gains)
            if not gres.success:  # retry from the mid-range gains of the first stage
                retry = self._gains_nlp.solve(lin0.D, lin0.Kp, lin0.Kd, gains0=point.gains,
                                              fixed_gains=fixed_gains)  # fmt: skip
                gres = retry if retry.success else gres
            x[sl["gains"]] = gres.gains / self._gain_scale
            iterations += gres.iterations
            elapsed += gres.solve_time
            if not gres.success:
                converged, status = False, f"Gains_{gres.status}"
        return self._result(comb, x, converged, status, iterations, elapsed, float(sol["f"]))

    def _point(self, comb: Combination, x) -> GraspPoint:
        sl = self._slices
        return GraspPoint(
            q=np.concatenate([comb.pose, x[sl["q_g"]]]),
            dims=x[sl["dims"]],
            gains=x[sl["gains"]] * self._gain_scale,
            geometry=comb.geometry,
            slopes=x[sl["slopes"]],
            mass=comb.mass,
            inertia=comb.inertia,
            wrench=comb.wrench,
            gravity=comb.gravity,
        )

    def _result(self, comb, x, converged, status, iterations, elapsed, objective) -> CodesignResult:
        sl = self._slices
        point = self._point(comb, x)
        message = ""
        try:
            ok, why, lin, crit, contacts, tau, residual = verify(self.problem, self.options, point)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            ok, why = False, f"re-verification raised {exc}"
            lin = crit = contacts = None
            tau, residual = np.full(self.problem.model.n_g, np.nan), math.nan
        if not converged:
            message = f"IPOPT: {status}"
        elif not ok:
            status, message = "Verification_Failed", why
        nan_k = np.full(self.problem.model.k, np.nan)
        return CodesignResult(
            success=bool(converged and ok),
            status=status,
            message=message,
            iterations=iterations,
            solve_time=elapsed,
            objective=objective,
            dims=x[sl["dims"]],
            q_g=x[sl["q_g"]],
            gains=x[sl["gains"]] * self._gain_scale,
            dn=contacts.dn if contacts is not None else x[sl["dn"]] * self._dn_scale,
            slopes=x[sl["slopes"]],
            f_n=contacts.f_n if contacts is not None else nan_k,
            f_t=contacts.f_t if contacts is not None else nan_k,
            forces=contacts.forces
            if contacts is not None
            else np.full((self.problem.model.k, 2), np.nan),
            tau_star=tau,
            alpha=float(crit.alpha) if crit is not None else math.nan,
            beta=float(crit.beta) if crit is not None else math.nan,
            gamma=float(crit.gamma) if crit is not None else math.nan,
            delta=float(crit.delta) if crit is not None else math.nan,
            margin=float(crit.margin) if crit is not None else math.nan,
            certified=bool(crit.certified) if crit is not None else False,
            decay_rate=lin.decay_rate if lin is not None else math.nan,
            residual=residual,
            point=replace(point, tau_star=tau) if lin is not None else point,
        )


@dataclass(frozen=True)
class GainsResult:
    """Outcome of a gains-only solve (IPOPT's claim; see :func:`verify` for the check).

    Attributes
    ----------
    success : bool
        IPOPT converged.
    status : str
        IPOPT's return status.
    iterations : int
        IPOPT iterations.
    gains : ndarray (n_gains,)
        Controller gains at the returned point.
    value : float
        The certified quantity at that point: the criterion margin lower bound
        [-] or the certified decay rate σ [1/s].
    solve_time : float
        Wall time [s].
    """

    success: bool
    status: str
    iterations: int
    gains: np.ndarray
    value: float
    solve_time: float


class GainsNLP:
    """Controller gains for a given grasp geometry: the last step of Algorithms 6.1/6.2.

    The gains enter the linearisation affinely and only in the gripper block,
    ``Kp = Kp0 + blkdiag(0, Kp_c(g))`` and ``Kd = Kd0 + blkdiag(0, Kd_c(g))``, so
    this small NLP takes the numeric ``D``, ``Kp0``, ``Kd0`` of a grasp linearised
    with zero gains as parameters. Built once; solved per grasp.

    Parameters
    ----------
    model : GraspModel
    gain_lower, gain_upper : array_like (n_gains,)
        Finite gain bounds.
    stability : {"criterion", "exact"}
        Criterion with margin ≥ ``margin_min``, or a Lyapunov certificate of decay
        rate ≥ ``sigma_min`` (:func:`codesign.stability.lyapunov_constraints`).
    omega0 : float
        Time scale [rad/s].
    objective : {"max", "min_gains"}
        Maximise the certified margin or decay rate, or minimise Σ (gain/bound)².
    """

    def __init__(self, model: GraspModel, gain_lower, gain_upper, stability="criterion",
                 omega0=1.0, objective="max", margin_min=1e-3, sigma_min=0.0, kappa=100.0,
                 ipopt=()):  # fmt: skip
        if stability not in ("criterion", "exact"):
            raise ModelError(
                f"GainsNLP: stability must be 'criterion' or 'exact', got {stability!r}"
            )
        if objective not in ("max", "min_gains"):
            raise ModelError(f"GainsNLP: objective must be 'max' or 'min_gains', got {objective!r}")
        self.model, self.stability = model, stability
        n, n_g = model.n, model.n_g
        lo = np.asarray(gain_lower, dtype=float)
        hi = np.asarray(gain_upper, dtype=float)
        self._scale = np.maximum(np.maximum(np.abs(lo), np.abs(hi)), 1e-12)
        self._lo, self._hi = lo / self._scale, hi / self._scale
        # ---- decision variables ----
        gains_hat = ca.SX.sym("gains_hat", model.controller.n_gains)  # gains / bound [-]
        # ---- parameters: the grasp linearised with zero gains ----
        D, Kp0, Kd0 = (ca.SX.sym(name, n, n) for name in ("D", "Kp0", "Kd0"))
        kp_c, kd_c = model.controller.matrices(gains_hat * self._scale, model.S)
        pad = ca.SX.zeros(3, 3)
        Kp = Kp0 + ca.diagcat(pad, kp_c) if n_g else Kp0
        Kd = Kd0 + ca.diagcat(pad, kd_c) if n_g else Kd0
        # ---- stability ----
        if stability == "criterion":
            block = criterion_constraints(D, Kp, Kd, omega0, margin_min)
            value, best = block.margin, -block.margin
        else:
            block = lyapunov_constraints(D, Kp, Kd, omega0, sigma_min, kappa=kappa)
            value, best = block.sigma, -block.sigma / omega0
        self._block = block
        J = best if objective == "max" else ca.sumsqr(gains_hat)
        x = ca.vertcat(gains_hat, block.x)
        p = ca.vertcat(ca.vec(D), ca.vec(Kp0), ca.vec(Kd0))
        opts = {"print_level": 0, "sb": "yes", "max_iter": 1000, "tol": 1e-10,
                "mu_strategy": "adaptive", "constr_viol_tol": 1e-10}  # fmt: skip
        opts.update(dict(ipopt))
        problem = {"x": x, "p": p, "f": J, "g": block.g}
        settings = {"ipopt": opts, "print_time": False, "error_on_fail": False}
        self.solver = ca.nlpsol("gains", "ipopt", problem, settings)
        self._value = ca.Function("certified_value", [x, p], [value], ["x", "p"], ["value"])
        self._n_gains = gains_hat.numel()

    def solve(self, D, Kp0, Kd0, gains0=None, fixed_gains=None) -> GainsResult:
        """Gains for the grasp with zero-gain linearisation ``(D, Kp0, Kd0)``.

        Parameters
        ----------
        D, Kp0, Kd0 : array_like (n, n)
            Mass, stiffness and damping matrices with all controller gains zero.
        gains0 : array_like (n_gains,), optional
            Initial guess (default mid-range).
        fixed_gains : array_like (n_gains,), optional
            Gains held fixed (NaN entries stay free).
        """
        lo, hi = self._lo.copy(), self._hi.copy()
        if fixed_gains is not None:
            fixed = np.asarray(fixed_gains, dtype=float) / self._scale
            mask = np.isfinite(fixed)
            lo, hi = np.where(mask, fixed, lo), np.where(mask, fixed, hi)
        g0 = 0.5 * (lo + hi) if gains0 is None else np.asarray(gains0, float) / self._scale
        g0 = np.clip(g0, lo, hi)
        kp_c, kd_c = self.model.controller.matrices(g0 * self._scale, self.model.S)
        n_g = self.model.n_g
        Kp_init, Kd_init = np.array(Kp0, dtype=float), np.array(Kd0, dtype=float)
        if n_g:
            Kp_init[3:, 3:] += kp_c
            Kd_init[3:, 3:] += kd_c
        try:
            x_blk = self._block.initial_guess(D, Kp_init, Kd_init)
        except (ValueError, np.linalg.LinAlgError):
            x_blk = self._block.x0
        blk = self._block
        x0 = np.clip(np.concatenate([g0, x_blk]), np.concatenate([lo, blk.lbx]),
                     np.concatenate([hi, blk.ubx]))  # fmt: skip
        p = np.concatenate([np.asarray(m, dtype=float).ravel(order="F") for m in (D, Kp0, Kd0)])
        start = time.perf_counter()
        sol = self.solver(x0=x0, p=p, lbx=np.concatenate([lo, blk.lbx]),
                          ubx=np.concatenate([hi, blk.ubx]), lbg=blk.lbg, ubg=blk.ubg)  # fmt: skip
        elapsed = time.perf_counter() - start
        stats = self.solver.stats()
        x = np.asarray(sol["x"]).ravel()
        return GainsResult(
            success=bool(stats.get("success", False)),
            status=str(stats.get("return_status", "unknown")),
            iterations=int(stats.get("iter_count", -1)),
            gains=x[: self._n_gains] * self._scale,
            value=float(self._value(x, p)),
            solve_time=elapsed,
        )


class _EmptyBlock:
    """No stability constraint (reachability and force feasibility only)."""

    x = ca.SX(0, 1)
    x0 = lbx = ubx = lbg = ubg = np.zeros(0)
    g = ca.SX(0, 1)
    g_names = ()

    def initial_guess(self, D, Kp, Kd):
        return np.zeros(0)


def build_nlp(problem: GraspProblem, options: NLPOptions | None = None) -> CodesignNLP:
    """Build the co-design NLP once for a problem and options."""
    return CodesignNLP(problem, NLPOptions() if options is None else options)
