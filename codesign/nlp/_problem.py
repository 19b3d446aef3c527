"""Descriptions, results and the numeric re-verification of the co-design NLP.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from codesign._util import reads_through
from codesign.errors import ModelError
from codesign.forces import friction_cone
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.stability import StabilityRecord, criterion

__all__ = ["DEFAULT_OMEGA0", "MARGIN_FLOOR", "OBJECTIVES", "STABILITY_MODES", "CodesignResult",
           "Combination", "GraspProblem", "NLPOptions", "Verification", "estimate_omega0",
           "verify"]  # fmt: skip

STABILITY_MODES = ("criterion", "exact", "none")
DEFAULT_OMEGA0 = 900.0
"""Default time scale of the stability encoding [rad/s] (:attr:`NLPOptions.omega0`)."""
MARGIN_FLOOR = 1e-6
"""Least criterion margin the NLP asks for [-]: ``margin_min`` below it is raised to it."""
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
        """Greatest ``|c|`` allowed: the friction margin times Walton's bound [-]."""
        return self.friction_margin * float(self.model.contact_law.slope_bound())

    def friction_cone(self) -> float:
        """The NLP's friction cone as a force ratio ``|f_t| / f_n`` [-].

        See :func:`codesign.forces.friction_cone`: the loading-slope bound
        ``|c| ≤ slope_max`` the NLP imposes, as a force ratio. The force stage,
        the pre-selection and :func:`verify` all use this cone.
        """
        return friction_cone(self.model.contact_law, self.friction_margin)


@dataclass(frozen=True)
class NLPOptions:
    """Solver-side choices of the co-design NLP.

    Parameters
    ----------
    stability : {"criterion", "exact"}
        ``criterion``: the papers' sufficient inequality in non-dimensional form with
        margin ≥ ``margin_min``; ``exact``: a Lyapunov certificate of decay rate
        ≥ ``sigma_min``.
    objective : {"forces", "max_margin", "min_size", "min_torque", "min_gains"}
        ``forces``: Σ|F_i|² (the papers'); ``max_margin``: maximise the criterion's
        margin (or the certified decay rate in exact mode); ``min_size``: Σ dims²;
        ``min_torque``: Σ τ*²; ``min_gains``: Σ (gain / gain bound)².
    margin_min : float
        Least criterion margin m [-] (criterion mode). The criterion is a strict
        inequality, so values below :data:`MARGIN_FLOOR` (1e-6) are raised to it:
        a margin of 0 would let the NLP stop on the boundary, where rounding
        decides the verdict.
    sigma_min : float
        Least certified decay rate [1/s] (exact mode).
    omega0 : float
        Time scale of the non-dimensional stability encoding [rad/s], default
        :data:`DEFAULT_OMEGA0` (900 rad/s: the order of the fast contact modes of
        grasps on rubber-like pads, where the criterion's terms are balanced);
        :func:`estimate_omega0` gives ``√λmax(D⁻¹ Kp_s)`` at a known grasp. The
        encoding is scale-free in exact arithmetic; ``omega0`` only conditions it.
    smoothing : float
        Sharpness of the smooth maximum in the clearance test [1/m]; the test is
        conservative by ``log(outline_samples)/smoothing``.
    ipopt : tuple of (str, value)
        IPOPT options passed verbatim (without the ``ipopt.`` prefix).
    verify_tol : float
        Relative tolerance of the numeric re-verification.
    pin_gains : bool
        Criterion mode: after a verified solve, replace the free gains by those
        that maximise the criterion margin at the solution's grasp (the geometry,
        forces and configuration held; :class:`~codesign.nlp.GainsNLP`, ties
        broken toward the upper gain bounds) and verify again; kept only if that
        verifies. Σ|F|² does not see the gains, so without it IPOPT stops
        anywhere in the certified gain set and a stored margin depends on where
        (the same pair stored 0.977 in one run, 0.997 in another). Default True.
    jit : bool
        Evaluate the NLP's functions as compiled C, compiled once per machine and
        NLP structure and cached on disk (:mod:`codesign.nlp._compiled`): the same
        iterates, 1.2–1.4× faster solves, about 30 s of compilation per NLP the
        first time. Default False.

    Notes
    -----
    Exact mode puts a Lyapunov certificate of decay rate ≥ ``sigma_min`` into the
    co-design NLP itself (:func:`codesign.stability.lyapunov_equation_constraints`:
    the Lyapunov *equation* in mass-normalised, time-scaled coordinates, whose
    solution is unique and well conditioned). A free 2n×2n LMI certificate did
    not converge reliably on stiff contact systems (frequencies spanning three
    decades). With ``objective="max_margin"`` exact mode minimises the certificate's
    mean eigenvalue (a smaller P keeps the shifted system further from the edge).
    """

    stability: str = "criterion"
    objective: str = "forces"
    margin_min: float = 1e-3
    sigma_min: float = 0.0
    omega0: float = DEFAULT_OMEGA0
    smoothing: float = 2000.0
    ipopt: tuple = field(default_factory=tuple)
    verify_tol: float = 1e-6
    pin_gains: bool = True
    jit: bool = False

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
        object.__setattr__(self, "margin_min", max(float(self.margin_min), MARGIN_FLOOR))
        if self.sigma_min < 0:
            raise ModelError(f"NLPOptions: sigma_min must be >= 0 [1/s], got {self.sigma_min}")
        if not self.omega0 > 0:
            raise ModelError(f"NLPOptions: omega0 must be > 0 [rad/s], got {self.omega0}")
        object.__setattr__(self, "ipopt", tuple((str(k), v) for k, v in dict(self.ipopt).items()))
        object.__setattr__(self, "jit", bool(self.jit))
        object.__setattr__(self, "pin_gains", bool(self.pin_gains))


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


@reads_through("stability", StabilityRecord)
@dataclass(frozen=True, eq=False)
class Verification:
    """The solution record: a grasp re-checked from the model alone (:func:`verify`).

    Every consumer of a solved grasp — the NLP's :class:`CodesignResult`, the
    cells of Algorithm 6.1, the refined scenarios, the results file — reads its
    numbers from this one record; nothing is verified twice.

    Attributes
    ----------
    ok : bool
        Every check passed (equilibrium, contact, force bounds, friction cone,
        torque limits, stability as the options ask).
    message : str
        The failed checks, ``"; "``-joined (empty when ``ok``).
    point : GraspPoint
        The grasp, with its balancing feed-forward torques ``tau_star`` set.
    dn : ndarray (k,)
        Penetrations [m].
    f_n, f_t : ndarray (k,)
        Normal and tangential contact forces [N].
    forces : ndarray (k, 2)
        Contact forces on the object (world) [N].
    tau_star : ndarray (n_g,)
        Feed-forward torques [N·m or N].
    stability : codesign.stability.StabilityRecord
        The numeric criterion quantities of the linearisation
        (docs/theory/stability.rst), whether the criterion certifies the grasp,
        and −max Re λ(A) from the model's eigenvalues; its fields ``alpha``,
        ``beta``, ``gamma``, ``delta`` [1/s², 1/s, 1/s², 1/s], ``margin`` [-],
        ``certified`` and ``decay_rate`` [1/s] read through as attributes.
    residual : float
        Largest equilibrium residual ``|Q(q*, 0)|`` [N or N·m].
    linearization : codesign.model.Linearization or None
        ``D``, ``Kp``, ``Kd``, ``A`` at the grasp (None when the check itself failed).
    """

    ok: bool
    message: str
    point: GraspPoint | None
    dn: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    forces: np.ndarray
    tau_star: np.ndarray
    stability: StabilityRecord
    residual: float
    linearization: object = None

    @classmethod
    def failed(cls, model: GraspModel, point: GraspPoint | None, message: str,
               dn=None) -> Verification:  # fmt: skip
        """The record of a grasp whose check could not be evaluated: NaN quantities.

        ``point`` is None when there was no grasp to check at all (e.g. an object
        with no feasible combination); :attr:`dims` and the like are then absent.
        """
        nan_k = np.full(model.k, np.nan)
        return cls(
            ok=False, message=message, point=point,
            dn=nan_k if dn is None else np.asarray(dn, dtype=float), f_n=nan_k, f_t=nan_k,
            forces=np.full((model.k, 2), np.nan), tau_star=np.full(model.n_g, np.nan),
            stability=StabilityRecord.nan(), residual=math.nan,
        )  # fmt: skip

    @property
    def dims(self) -> np.ndarray:
        """Design dimensions [m]."""
        return self.point.dims

    @property
    def q_g(self) -> np.ndarray:
        """Joint configuration [rad or m]."""
        return np.asarray(self.point.q)[3:]

    @property
    def gains(self) -> np.ndarray:
        """Controller gains (``model.controller.gain_names``)."""
        return self.point.gains

    @property
    def slopes(self) -> np.ndarray:
        """Loading slopes c [-]."""
        return self.point.slopes

    @property
    def total_force(self) -> float:
        """``Σ (f_n² + f_t²)`` [N²]."""
        return float(np.sum(np.square(self.f_n) + np.square(self.f_t)))


def _through(name: str, doc: str) -> property:
    """A read-only attribute of :class:`CodesignResult` read from its :class:`Verification`."""
    return property(lambda self: getattr(self.verification, name), doc=doc)


@reads_through("verification", StabilityRecord)
@dataclass(frozen=True, eq=False)
class CodesignResult:
    """Outcome of one co-design solve: IPOPT's account and the :class:`Verification`.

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
    verification : Verification
        The grasp at the returned point, re-checked from the model. Its fields
        (``dims``, ``q_g``, ``gains``, ``dn``, ``slopes``, ``f_n``, ``f_t``,
        ``forces``, ``tau_star``, ``residual``, ``point``) and those of its
        :class:`~codesign.stability.StabilityRecord` (``alpha`` … ``margin``,
        ``certified``, ``decay_rate``) read through as attributes.
    least_violation : float
        The least constraint violation of any iterate [scaled constraint units]
        when the solve tracked it (:meth:`CodesignNLP.screen` does), else NaN.
    """

    success: bool
    status: str
    message: str
    iterations: int
    solve_time: float
    objective: float
    verification: Verification
    least_violation: float = math.nan

    point = _through("point", "GraspPoint: the grasp, with ``tau_star`` set.")
    dims = _through("dims", "Design dimensions [m].")
    q_g = _through("q_g", "Joint configuration [rad or m].")
    gains = _through("gains", "Controller gains.")
    dn = _through("dn", "Penetrations [m].")
    slopes = _through("slopes", "Loading slopes [-].")
    f_n = _through("f_n", "Normal contact forces [N].")
    f_t = _through("f_t", "Tangential contact forces [N].")
    forces = _through("forces", "Contact forces on the object (world) [N].")
    tau_star = _through("tau_star", "Feed-forward torques [N·m or N].")
    residual = _through("residual", "Largest equilibrium residual [N or N·m].")


def estimate_omega0(model: GraspModel, point: GraspPoint) -> float:
    """A time scale [rad/s] for the stability encoding: √λmax(D⁻¹ Kp_s) at a grasp."""
    lin = model.linearize(point)
    ks = (lin.Kp + lin.Kp.T) / 2
    lam = np.linalg.eigvals(np.linalg.solve(lin.D, ks)).real
    return float(math.sqrt(max(np.max(lam), 1e-12)))


def verify(problem: GraspProblem, options: NLPOptions, point: GraspPoint, tau_star=None):
    """Numeric re-check of a grasp from the model alone: the solution record.

    The equilibrium (feed-forward torques that balance the grasp, unless
    ``tau_star`` is given), the contact state, the force bounds, the problem's
    friction cone (:meth:`GraspProblem.friction_cone`, the one the NLP imposes),
    the torque limits, and the stability the options ask for (eigenvalues, and
    the criterion with ``margin_min`` or the decay rate ``sigma_min``).

    Parameters
    ----------
    problem : GraspProblem
    options : NLPOptions
    point : GraspPoint
    tau_star : array_like (n_g,), optional
        Feed-forward torques [N·m or N]; default the balancing ones.

    Returns
    -------
    Verification
    """
    model = problem.model
    eq = model.equilibrium(point)
    tau = eq.tau_star if tau_star is None else np.asarray(tau_star, dtype=float)
    point = replace(point, tau_star=tau)
    lin = model.linearize(point)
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
    if np.any(np.abs(contacts.f_t) > problem.friction_cone() * contacts.f_n * (1 + 1e3 * tol)):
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
    return Verification(
        ok=not problems, message="; ".join(problems), point=point, dn=contacts.dn,
        f_n=contacts.f_n, f_t=contacts.f_t, forces=contacts.forces, tau_star=tau,
        stability=StabilityRecord.of(crit, sigma), residual=residual, linearization=lin,
    )  # fmt: skip
