"""The co-design NLP itself: built once per (problem, options), solved per combination.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import functools
import itertools
import math
import time
from dataclasses import dataclass, replace

import casadi as ca
import numpy as np

from codesign._util import frozen, rotation_sx
from codesign.errors import ModelError
from codesign.model import GraspPoint
from codesign.nlp._compiled import compiled_oracle, nlp_function
from codesign.nlp._policy import (
    STATUS_ITERATION_LIMIT,
    STATUS_STALLED,
    IterationGuard,
    SolvePolicy,
    raise_on_stop_request,
)
from codesign.nlp._problem import (
    CodesignResult,
    Combination,
    GraspProblem,
    NLPOptions,
    Verification,
    verify,
)
from codesign.stability import criterion_constraints, lyapunov_equation_constraints

_TRACK_ONLY = SolvePolicy(stall_window=0, extend_to=0)
"""Arms the guard of a screen to track the least constraint violation only (no stall
rule, no extension)."""

__all__ = ["STAGED_OMEGA0", "CodesignNLP", "ContactSymbols", "SolverInputs", "VariableLayout",
           "build_nlp"]  # fmt: skip

GAIN_TIE = 1e-6
"""Weight [-] of the gain pin's tie-break toward the upper gain bounds (:class:`GainsNLP`)."""

STAGED_OMEGA0 = 30.0
"""Time scale [rad/s] of the exact mode's staged fallback (the slow modes' scale)."""


@dataclass(frozen=True)
class VariableLayout:
    """Where each group of decision variables sits in the NLP's vector ``x``.

    Parameters
    ----------
    dims, q_g, gains, dn, slopes, contact, block : slice
        Dimensions [m]; joints [rad or m]; gains divided by ``gain_scale`` [-];
        penetrations divided by ``dn_scale`` [-]; loading slopes [-]; contact
        position variables (empty unless the contacts are variables); the
        stability block's variables (certificate entries, slacks).
    gain_scale : ndarray (n_gains,)
        Gain scaling (the larger bound magnitude of each gain).
    dn_scale : float
        Penetration scaling [m].
    """

    dims: slice
    q_g: slice
    gains: slice
    dn: slice
    slopes: slice
    contact: slice
    block: slice
    gain_scale: np.ndarray
    dn_scale: float

    def as_dict(self) -> dict:
        names = ("dims", "q_g", "gains", "dn", "slopes", "contact", "block")
        return {name: getattr(self, name) for name in names}


@dataclass(frozen=True)
class SolverInputs:
    """The arrays one IPOPT call receives (scaled variables, see :class:`VariableLayout`)."""

    x0: np.ndarray
    p: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    lbg: np.ndarray
    ubg: np.ndarray


@dataclass(frozen=True)
class ContactSymbols:
    """The contact geometry as the NLP builder sees it (symbolic).

    Parameters
    ----------
    points, normals : casadi.SX (2, k)
        Contact points [m] and outward unit normals, body frame.
    curvature : casadi.SX (k,)
        Signed curvature [1/m].
    p : casadi.SX
        The parameters these depend on (first in the NLP's parameter vector).
    x : casadi.SX
        Decision variables they depend on (empty when the contacts are given).
    constraints : tuple of (name, expr, lower, upper)
        Constraints the geometry brings.
    """

    points: ca.SX
    normals: ca.SX
    curvature: ca.SX
    p: ca.SX
    x: ca.SX
    constraints: tuple


class CodesignNLP:
    """The co-design NLP, built once; :meth:`solve` many times.

    Use :func:`build_nlp` to create it.
    """

    def __init__(self, problem: GraspProblem, options: NLPOptions, *, skew_floor: float = 0.0):
        self.problem = problem
        self.options = options
        self._skew_floor = float(skew_floor)  # see codesign.stability.criterion_constraints
        self._staged = None  # exact mode's fallback NLPs, built on first need
        self._gains_pin = None  # the margin-maximising gains NLP, built on first need
        self._screen = None  # the geometry NLP (no stability block), built on first need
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
        contact = self._contact_geometry(k)  # points, normals, curvature (body frame)
        points, normals = contact.points, contact.normals
        pose = SX.sym("pose", 3)  # object pose [m, m, rad]
        mass, inertia = SX.sym("mass"), SX.sym("inertia")
        wrench, gravity = SX.sym("wrench", 3), SX.sym("gravity", 2)
        outline_p = SX.sym("outline_points", 2, nb)
        outline_n = SX.sym("outline_normals", 2, nb)
        p = ca.vertcat(
            contact.p, pose, mass, inertia, wrench, gravity, ca.vec(outline_p), ca.vec(outline_n)
        )

        q_star = ca.vertcat(pose, q_g)
        rot = rotation_sx(pose[2])
        geo = {"points": points, "normals": normals, "curvature": contact.curvature}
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
        for name, expr, lo, hi in contact.constraints:
            add(expr, lo, hi, name)  # the contact geometry's own constraints (if any)
        for name, along, length in self._pads_on_links(dims):
            add(along - length, -math.inf, 0, f"on_link_{name}")  # a pad stays on its link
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
            block = criterion_constraints(
                D, Kp, Kd, opt.omega0, opt.margin_min, skew_floor=self._skew_floor
            )
            stab_objective = -block.margin
        elif opt.stability == "none":
            block = _EmptyBlock()
            stab_objective = SX(0)
        else:  # exact: a Lyapunov certificate of decay rate ≥ σ_min in this same NLP
            block = lyapunov_equation_constraints(D, Kp, Kd, opt.omega0, opt.sigma_min)
            stab_objective = ca.trace(block.P) / block.P.shape[0]  # small P: far from the edge
        self._block = block

        # ---- objective ----
        if opt.objective == "forces":
            J = ca.sumsqr(ca.vertcat(f_n, f_t)) / (k * prob.f_min**2)  # Σ|F_i|² (the papers'), O(1)
        elif opt.objective == "max_margin":
            J = stab_objective
        elif opt.objective == "min_size":
            J = ca.sumsqr(dims)
        elif opt.objective == "min_torque":
            J = ca.sumsqr(eq["tau_star"] / prob.torque_limits) if n_g else SX(0)
        else:
            J = ca.sumsqr(gains_hat)

        x_own = ca.vertcat(dims, q_g, gains_hat, dn_hat, slopes, contact.x)
        sizes = np.cumsum([0, nd, n_g, ng, k, k, contact.x.numel(), block.x.numel()])
        self.layout = VariableLayout(
            *(slice(int(a), int(b)) for a, b in itertools.pairwise(sizes)),
            gain_scale=frozen(self._gain_scale), dn_scale=self._dn_scale,
        )  # fmt: skip
        x = ca.vertcat(x_own, block.x)
        g_all = ca.vertcat(*g, block.g)
        self._lbg = np.concatenate([np.asarray(lbg, dtype=float), block.lbg])
        self._ubg = np.concatenate([np.asarray(ubg, dtype=float), block.ubg])
        self.g_names = tuple(g_names) + block.g_names
        ipopt = self._ipopt_defaults()
        ipopt.update(dict(opt.ipopt))
        # per-attempt iteration limits, the stall rule and stop requests, inside IPOPT's loop
        self.guard = IterationGuard("codesign_guard", x.numel(), g_all.numel(), p.numel())
        solver_options = {"ipopt": ipopt, "print_time": False, "error_on_fail": False,
                          "iteration_callback": self.guard}  # fmt: skip
        nlp = {"x": x, "p": p, "f": J, "g": g_all}
        if opt.jit:  # the same functions, compiled once per machine (codesign.nlp._compiled)
            nlp = compiled_oracle(nlp, f"co-design ({opt.stability})")
        self.solver = ca.nlpsol("codesign", "ipopt", nlp, solver_options)
        self.n_x, self.n_p = x.numel(), p.numel()
        # kept for the warm-start solver of the same NLP (codesign.nlp._warm), built on need
        self._expressions = {"x": x, "p": p, "f": J, "g": g_all}
        self._solver_options = solver_options

    def regularizer(self, dims, gains_hat):
        """Σ((dims − nominal)/range)² + Σ(ĝ − ĝ_mid)²: the distance of a design from the
        topology's nominal dimensions and the middle of the gain bounds [-].

        Ranges are the topology's dimension bounds (a fixed dimension adds a
        constant); gains are scaled by :attr:`VariableLayout.gain_scale`, so both
        sums are O(1). Added to an objective that leaves some of them free (Σ|F|²
        does not see the gains), it makes the optimum an isolated point: the
        refinement's second stage (:func:`codesign.synthesis.refine`) uses it. Not
        part of this NLP's own objective: with L-BFGS its weak curvature costs the
        per-pair solves their convergence (21 → 4 feasible pairs on the demo
        study at weight 1e-3).
        """
        topo, prob = self.problem.model.topology, self.problem
        width = np.maximum(topo.dimension_upper - topo.dimension_lower, 1e-9)
        mid = 0.5 * (prob.gain_lower + prob.gain_upper) / self._gain_scale
        return ca.sumsqr((dims - topo.dimension_nominal) / width) + ca.sumsqr(gains_hat - mid)

    @functools.cached_property
    def oracle(self) -> ca.Function:
        """The NLP as an SX Function ``nlp: (x, p) -> (f, g)`` (symbolic, even with ``jit``).

        For assembling larger NLPs from this one (the multi-scenario refinement).
        """
        return nlp_function(self._expressions)

    def _ipopt_defaults(self) -> dict:
        """IPOPT options before the study's own (L-BFGS: the Hessian of the stability
        block is costly and rarely needed with the contacts fixed)."""
        return {"print_level": 0, "sb": "yes", "max_iter": 500, "tol": 1e-8,
                "hessian_approximation": "limited-memory"}  # fmt: skip

    def _contact_geometry(self, k: int) -> ContactSymbols:
        """The contacts as NLP parameters (subclasses may make them variables)."""
        points = ca.SX.sym("points", 2, k)  # contact points, body frame [m]
        normals = ca.SX.sym("normals", 2, k)  # outward unit normals, body frame [-]
        curvature = ca.SX.sym("curvature", k)  # signed curvature [1/m]
        p = ca.vertcat(ca.vec(points), ca.vec(normals), curvature)
        return ContactSymbols(points, normals, curvature, p, ca.SX(0, 1), ())

    def _pads_on_links(self, dims):
        """(pad name, offset along its link, link length) for pads fixed to a link [m]."""
        topo = self.problem.model.topology

        def value(v):
            return dims[topo.dimension_index(v)] if isinstance(v, str) else float(v)

        out = []
        for chain in topo.chains:
            for j, pad in enumerate(chain.pads):
                if pad.link >= 0:
                    name = pad.name or f"{chain.name}_{j}"
                    out.append((name, value(pad.along), value(chain.links[pad.link].length)))
        return out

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
    def parameters(self, comb: Combination, contact_parameters=None) -> np.ndarray:
        """The parameter vector of a combination.

        ``contact_parameters`` replaces the combination's contact geometry (the
        leading block) when a subclass makes the contacts variables.
        """
        k, nb = self.problem.model.k, self.problem.outline_samples
        if comb.geometry.k != k:
            raise ModelError(
                f"CodesignNLP: the topology has {k} pads, the combination {comb.geometry.k}"
            )
        if comb.outline_points.shape != (nb, 2) or comb.outline_normals.shape != (nb, 2):
            raise ModelError(f"CodesignNLP: the outline must have {nb} points and normals (N, 2)")
        if contact_parameters is None:
            geo = comb.geometry
            contact_parameters = np.concatenate(
                [geo.points.T.ravel(order="F"), geo.normals.T.ravel(order="F"), geo.curvature]
            )
        return np.concatenate([
            np.asarray(contact_parameters, dtype=float), comb.pose, [comb.mass, comb.inertia],
            comb.wrench, comb.gravity, comb.outline_points.T.ravel(order="F"),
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
        max_iter: float = math.inf,
        stall: SolvePolicy | None = None,
        pin: bool = True,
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
        max_iter : int, optional
            IPOPT iterations of this solve (at most IPOPT's own ``max_iter``); a
            solve stopped there reports ``Maximum_Iterations_Exceeded``.
        stall : SolvePolicy, optional
            Apply its stall rule (a solve stopped by it reports ``Stalled``).
        pin : bool
            Pin a verified solve's gains (:attr:`NLPOptions.pin_gains`); False leaves
            them as IPOPT returned them (the same grasp, forces and success: the pin
            changes only the gains), for a caller that pins only the grasp it keeps
            by solving it again (:func:`codesign.planning.exhaustive_plan`).

        Raises
        ------
        codesign.errors.RunInterrupted
            A stop was requested (:mod:`codesign._runtime.interrupt`) during the solve.
        """
        lo, hi = self._cell(dims_lower, dims_upper)
        inputs = self.solver_inputs(comb, lo, hi, dims0=dims0, q_g0=q_g0, gains0=gains0,
                                    fixed_gains=fixed_gains, staged=staged)  # fmt: skip
        run = self._run(inputs, max_iter, stall)
        result = self._result(comb, *run)
        if pin and result.success and self._pins_gains(fixed_gains):
            result = self._pin_gains(comb, run, result, fixed_gains)
        if self.options.stability == "exact" and not result.success:
            staged_result = self._staged_exact(comb, lo, hi, dims0, q_g0, gains0, fixed_gains,
                                               staged, run[0], result)  # fmt: skip
            if staged_result is not None:
                return staged_result
        return result

    @property
    def screen_nlp(self) -> CodesignNLP:
        """The geometry NLP: this one without its stability constraints (built on first use).

        A relaxation of this NLP (same variables before the stability block, same
        constraints but those), with IPOPT's ``expect_infeasible_problem`` so that
        it gives up on an infeasible pair quickly (~25 iterations on the demo study).
        """
        if self._screen is None:
            ipopt = dict(self.options.ipopt)
            ipopt.setdefault("expect_infeasible_problem", "yes")
            options = replace(self.options, stability="none", ipopt=tuple(ipopt.items()))
            self._screen = CodesignNLP(self.problem, options)
        return self._screen

    def screen(self, comb: Combination, dims_lower=None, dims_upper=None, *, dims0=None,
               q_g0=None, max_iter: float = math.inf) -> CodesignResult:  # fmt: skip
        """Solve the geometry NLP (:attr:`screen_nlp`) from the start :meth:`solve` would use.

        Its feasible set contains this NLP's, so when IPOPT finds it locally
        infeasible (``Infeasible_Problem_Detected``) from this start, the full solve
        would mostly confirm it more slowly (without the stability block's ~90 % of
        the variables). A local verdict is not a proof, though: the result carries
        the least constraint violation the screen reached (``least_violation``), by
        which :class:`SolvePolicy` (``confirm_below``) lets the full solve decide
        near-feasible rejections. Returns the geometry NLP's result.
        """
        screen = self.screen_nlp
        result = screen.solve(comb, dims_lower, dims_upper, dims0=dims0, q_g0=q_g0,
                              max_iter=max_iter, stall=_TRACK_ONLY)  # fmt: skip
        best = screen.guard.best
        return replace(result, least_violation=float(best[-1]) if best else math.nan)

    def _cell(self, dims_lower, dims_upper) -> tuple[np.ndarray, np.ndarray]:
        topo = self.problem.model.topology
        lo = topo.dimension_lower if dims_lower is None else np.asarray(dims_lower, dtype=float)
        hi = topo.dimension_upper if dims_upper is None else np.asarray(dims_upper, dtype=float)
        if lo.shape != (topo.n_dims,) or hi.shape != (topo.n_dims,) or np.any(lo > hi):
            raise ModelError(
                "CodesignNLP.solve: dimension bounds must be n_dims values with lower <= upper"
            )
        return lo, hi

    def solver_inputs(self, comb: Combination, dims_lower=None, dims_upper=None, *, dims0=None,
                      q_g0=None, gains0=None, fixed_gains=None, staged: bool = False,
                      contact_parameters=None) -> SolverInputs:  # fmt: skip
        """The scaled start, parameters and bounds :meth:`solve` hands to IPOPT.

        Same arguments as :meth:`solve` (and ``contact_parameters`` as in
        :meth:`parameters`); used to assemble larger NLPs from this one (the
        multi-scenario refinement) with exactly the bounds, scalings and stability
        warm start of a single solve.
        """
        prob, model = self.problem, self.problem.model
        topo = model.topology
        lo, hi = self._cell(dims_lower, dims_upper)
        lay = self.layout
        lbx = np.full(self.n_x, -np.inf)
        ubx = np.full(self.n_x, np.inf)
        x0 = np.zeros(self.n_x)
        lbx[lay.dims], ubx[lay.dims] = lo, hi
        d0 = np.clip(topo.dimension_nominal if dims0 is None else np.asarray(dims0, float), lo, hi)
        x0[lay.dims] = d0
        lbx[lay.q_g], ubx[lay.q_g] = topo.joint_lower, topo.joint_upper
        qg0 = np.asarray(topo.q_nominal if q_g0 is None else q_g0, dtype=float)
        x0[lay.q_g] = np.clip(qg0, topo.joint_lower, topo.joint_upper)
        g_lo, g_hi = prob.gain_lower / lay.gain_scale, prob.gain_upper / lay.gain_scale
        if fixed_gains is not None:
            fixed = np.asarray(fixed_gains, dtype=float) / lay.gain_scale
            mask = np.isfinite(fixed)
            g_lo, g_hi = np.where(mask, fixed, g_lo), np.where(mask, fixed, g_hi)
        lbx[lay.gains], ubx[lay.gains] = g_lo, g_hi
        gain_guess = 0.5 * (g_lo + g_hi) if gains0 is None else np.asarray(gains0) / lay.gain_scale
        x0[lay.gains] = np.clip(gain_guess, g_lo, g_hi)
        dn_hat0 = comb.dn / lay.dn_scale
        x0[lay.dn], x0[lay.slopes] = dn_hat0, comb.slopes
        if staged:
            lbx[lay.dn] = ubx[lay.dn] = dn_hat0
            lbx[lay.slopes] = ubx[lay.slopes] = comb.slopes
        else:
            lbx[lay.dn], ubx[lay.dn] = 1e-4, np.inf  # δn ≥ 0.1 µm keeps √δn real
            lbx[lay.slopes], ubx[lay.slopes] = (
                -prob.slope_max,
                prob.slope_max,
            )  # friction and slope bounds
        lbx[lay.block], ubx[lay.block] = self._block.lbx, self._block.ubx
        # warm start of the stability slacks from the numeric linearisation at x0 (none
        # without a stability block: the geometry screen would linearise for nothing)
        if self._block.x.numel():
            try:
                lin0 = model.linearize(self.point(comb, x0))
                x0[lay.block] = self._block.initial_guess(lin0.D, lin0.Kp, lin0.Kd)
            except (RuntimeError, ValueError, np.linalg.LinAlgError):
                x0[lay.block] = self._block.x0
        x0 = np.clip(x0, lbx, ubx)
        p = self.parameters(comb, contact_parameters)
        if p.size != self.n_p:
            raise ModelError(f"CodesignNLP: {p.size} parameters given, the NLP has {self.n_p}")
        return SolverInputs(x0, p, lbx, ubx, self._lbg.copy(), self._ubg.copy())

    def _run(self, inputs: SolverInputs, max_iter: float = math.inf, stall=None):
        """One IPOPT call: ``(x, converged, status, iterations, time [s], objective)``.

        ``max_iter`` limits this call's iterations (below IPOPT's own ``max_iter``);
        ``stall`` is a :class:`SolvePolicy` whose stall rule applies. A stop request
        (:mod:`codesign._runtime.interrupt`) ends the solve inside IPOPT's loop and raises
        :class:`~codesign.errors.RunInterrupted`: a truncated solve is never a result.
        """
        if stall is None:
            self.guard.arm(max_iter)
        else:
            self.guard.arm(max_iter, inputs.lbg, inputs.ubg, stall.stall_window,
                           stall.stall_factor, stall.stall_tol, stall.extend_to,
                           stall.promising_tol, stall.promising_factor)  # fmt: skip
        start = time.perf_counter()
        sol = self.solver(x0=inputs.x0, p=inputs.p, lbx=inputs.lbx, ubx=inputs.ubx,
                          lbg=inputs.lbg, ubg=inputs.ubg)  # fmt: skip
        elapsed = time.perf_counter() - start
        stats = self.solver.stats()
        status = str(stats.get("return_status", "unknown"))
        iterations = int(stats.get("iter_count", -1))
        status = self.guarded_status(status)
        x = np.asarray(sol["x"]).ravel()
        converged = bool(stats.get("success", False))
        return x, converged, status, iterations, elapsed, float(sol["f"])

    def guarded_status(self, status: str) -> str:
        """IPOPT's status after a call with :attr:`guard` armed: why it stopped, or raise.

        ``User_Requested_Stop`` becomes ``Maximum_Iterations_Exceeded`` or
        ``Stalled`` as the guard decided; a stop request raises
        :class:`~codesign.errors.RunInterrupted` (a truncated solve is no result).
        """
        raise_on_stop_request()
        if status == "User_Requested_Stop":
            return {"iteration_limit": STATUS_ITERATION_LIMIT,
                    "stalled": STATUS_STALLED}.get(self.guard.reason, status)  # fmt: skip
        return status

    def _pins_gains(self, fixed_gains) -> bool:
        """Whether a verified solve's gains are pinned (:attr:`NLPOptions.pin_gains`)."""
        opt, n = self.options, self.problem.model.controller.n_gains
        if not (opt.pin_gains and opt.stability == "criterion" and n):
            return False
        return fixed_gains is None or not np.all(np.isfinite(np.asarray(fixed_gains, float)))

    def _pin_gains(self, comb, run, result: CodesignResult, fixed_gains) -> CodesignResult:
        """``result`` with the margin-maximising gains at its grasp, if that verifies.

        The gains enter the linearisation affinely, so the grasp linearised with
        zero gains and :class:`~codesign.nlp.GainsNLP` (objective ``max``) give
        the best certified margin of this geometry, forces and configuration. The
        time of that small solve (4 gains and the criterion's slacks) is added to
        the result's, not its iterations: those count the co-design NLP's. Where
        the margin is 1 at any symmetric gains (a symmetric stiffness matrix: no
        tangential load) the pin ends acceptably on that plateau, so those gains
        are not unique; the stored margin, 1, is.
        """
        from codesign.nlp._gains import GainsNLP

        prob, model = self.problem, self.problem.model
        if self._gains_pin is None:
            self._gains_pin = GainsNLP(model, prob.gain_lower, prob.gain_upper, "criterion",
                                       self.options.omega0, objective="max",
                                       margin_min=self.options.margin_min,
                                       tie=GAIN_TIE)  # fmt: skip
        x, converged, status, iterations, elapsed, objective = run
        try:
            lin0 = model.linearize(replace(result.point, gains=np.zeros(len(result.point.gains)),
                                           tau_star=None))  # fmt: skip
            pin = self._gains_pin.solve(lin0.D, lin0.Kp, lin0.Kd, gains0=result.point.gains,
                                        fixed_gains=fixed_gains)  # fmt: skip
        except (RuntimeError, ValueError, np.linalg.LinAlgError):
            return result
        if not pin.success:
            return result
        x = np.array(x, dtype=float)
        x[self.layout.gains] = pin.gains / self._gain_scale
        pinned = self._result(comb, x, converged, status, iterations, elapsed + pin.solve_time,
                              objective)  # fmt: skip
        return pinned if pinned.success else result

    def _staged_exact(self, comb, lo, hi, dims0, q_g0, gains0, fixed_gains, staged, x, joint):
        """Exact-mode fallback when the joint solve fails: geometry, then certified gains.

        The co-design NLP without a stability block finds dimensions, configuration
        and forces; :class:`~codesign.nlp.GainsNLP` then looks for gains with a
        Lyapunov certificate of ``σ ≥ σ_min`` (a separate NLP, time scale
        ``STAGED_OMEGA0``). The result is verified like any other; its status says
        ``(staged)``. Returns None if the fallback does not verify either.
        """
        from codesign.nlp._gains import GainsNLP

        if self._staged is None:
            prob, opt = self.problem, self.options
            self._staged = (
                CodesignNLP(prob, replace(opt, stability="none")),
                GainsNLP(
                    prob.model,
                    prob.gain_lower,
                    prob.gain_upper,
                    "exact",
                    STAGED_OMEGA0,
                    objective="max",
                    sigma_min=opt.sigma_min,
                ),
            )
        geometry_nlp, gains_nlp = self._staged
        geo = geometry_nlp.solve(comb, lo, hi, dims0=dims0, q_g0=q_g0, gains0=gains0,
                                 fixed_gains=fixed_gains, staged=staged)  # fmt: skip
        if geo.point is None or not geo.status.startswith("Solve_Succeeded"):
            return None
        model = self.problem.model
        lin0 = model.linearize(replace(geo.point, gains=np.zeros(model.controller.n_gains),
                                       tau_star=None))  # fmt: skip
        gres = gains_nlp.solve(lin0.D, lin0.Kp, lin0.Kd, fixed_gains=fixed_gains)
        if not gres.success:
            return None
        sl = self.layout
        x = np.array(x, dtype=float)
        x[sl.dims], x[sl.q_g] = geo.dims, geo.q_g
        x[sl.gains] = gres.gains / self._gain_scale
        x[sl.dn], x[sl.slopes] = geo.dn / self._dn_scale, geo.slopes
        result = self._result(comb, x, True, f"{gres.status} (staged)",
                              joint.iterations + geo.iterations + gres.iterations,
                              joint.solve_time + geo.solve_time + gres.solve_time,
                              geo.objective)  # fmt: skip
        return result if result.success else None

    def point(self, comb: Combination, x) -> GraspPoint:
        """The grasp a decision vector ``x`` (as IPOPT sees it) describes, for ``comb``."""
        sl = self.layout
        return GraspPoint(
            q=np.concatenate([comb.pose, x[sl.q_g]]),
            dims=x[sl.dims],
            gains=x[sl.gains] * self._gain_scale,
            geometry=comb.geometry,
            slopes=x[sl.slopes],
            mass=comb.mass,
            inertia=comb.inertia,
            wrench=comb.wrench,
            gravity=comb.gravity,
        )

    def _result(self, comb, x, converged, status, iterations, elapsed, objective) -> CodesignResult:
        point = self.point(comb, x)
        try:
            record = verify(self.problem, self.options, point)
        except (RuntimeError, ValueError, np.linalg.LinAlgError) as exc:
            dn = x[self.layout.dn] * self._dn_scale
            record = Verification.failed(self.problem.model, point, f"re-verification raised {exc}",
                                         dn=dn)  # fmt: skip
        message = ""
        if not converged:
            message = f"IPOPT: {status}"
        elif not record.ok:
            status, message = "Verification_Failed", record.message
        return CodesignResult(
            success=bool(converged and record.ok), status=status, message=message,
            iterations=iterations, solve_time=elapsed, objective=objective, verification=record,
        )  # fmt: skip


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
