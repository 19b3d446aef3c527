"""Algorithm 6.2 — grasp planning for a given gripper, and the per-grasp steps it shares with 6.1.

MODEL.md §8 (seed 000 §6, seed 003). The gripper's dimensions are given (the
caller may leave some free, e.g. the base position). For each k-combination of
boundary samples: the force distribution (``min Σ|F_i|²``), the reachability of
the pad placements and stabilising gains by the co-design NLP with fixed
dimensions (lower = upper bounds); the stable grasp with the least total force
``Σ|F_i|²`` is selected and the others are ranked.

Search options (seed 003):

- ``preselect``: two cheap necessary tests before the force stage — the pad-pair
  distances a combination needs must lie within the gripper's range (sampled over
  the joints and free dimensions, widened by the sampling error and the
  penetration range), and the load must be balanceable inside the friction cones
  (:func:`codesign.forces.preselect`);
- ``first_feasible``: evaluate in ascending force-stage order and stop at the
  first grasp that meets every limit (verified by :func:`codesign.nlp.verify`
  inside :meth:`CodesignNLP.solve`);
- ``mode="continuous"``: the NLP takes the contact geometry as parameters, so
  contact positions cannot be NLP variables without changing :mod:`codesign.nlp`.
  Continuous mode is therefore a **local refinement** of the arc-length positions:
  from each of the ``multistart`` best discrete grasps, the k positions are moved
  on a ``3^k`` pattern of steps ``±h`` (``h`` = half the sample spacing, halved
  each round, ``rounds`` times) through :meth:`Shape.point_at`; each pattern is
  force-staged in one batch and at most ``local_solves`` of its points are solved,
  in ascending force order; the centre moves to the first improvement. It finds
  grasps between the samples, not a gradient optimum over positions.

Exactness of the search: the force stage uses exactly the NLP's friction cone and
force bounds, so it is a relaxation of the NLP and its ``Σ|F|²`` is a lower bound
of the NLP's. Combinations are solved in ascending order of that bound and the
search stops when the bound reaches the best verified grasp: the result is the
one exhaustive evaluation of every combination by the same NLP would select (up
to ``bound_tol`` and to the NLP finding each combination's optimum from its
starts). By default (``staged=False``) the NLP re-optimises penetrations and
slopes; ``staged=True`` fixes them at the force stage's least-force distribution
(seed 000's algorithm literally; it misses grasps whose least-force
distribution cannot be stabilised, and on the whole-arm benchmark it needs more
solves, not fewer).

Before the NLP, a batched reach search (:class:`ReachSolver`) places the pads
on the contacts; a combination it cannot reach is ``Unreachable``, and when the
placements are isolated (free joints and dimensions ≤ 2k) and all of them put a
link inside the object it is a ``Collision`` — neither costs an NLP solve.

The shared steps: :class:`ObjectScenario`, :func:`enumerate_combinations`,
:func:`force_stage` and :class:`ReachSolver` (projected Levenberg–Marquardt
placements of the pads on the contacts, batched over a grid of joint starts).

Import convention::

    import codesign as cds
    nlp = cds.nlp.build_nlp(problem, options)             # once
    planner = cds.planning.Planner(nlp, cds.planning.PlanOptions(samples=36))
    plan = planner.plan(scenario, dims, free=("base_x", "base_y"))
"""

from __future__ import annotations

import itertools
import math
import time
import weakref
from collections import Counter, OrderedDict
from dataclasses import dataclass, field, replace

import casadi as ca
import numpy as np

from codesign import forces
from codesign.contact import effective_radius
from codesign.errors import ModelError
from codesign.model import ContactGeometry, GraspModel
from codesign.nlp import CodesignNLP, CodesignResult, Combination, GraspProblem
from codesign.objects import Boundary, Shape

__all__ = [
    "PLAN_MODES",
    "CombinationSet",
    "ForceStage",
    "ObjectScenario",
    "Placements",
    "PlanGrasp",
    "PlanOptions",
    "PlanResult",
    "PlanTimings",
    "Planner",
    "ReachSolver",
    "body_boundary",
    "enumerate_combinations",
    "force_stage",
    "friction_coefficient",
    "pad_radii",
    "penetration_bounds",
    "plan_grasp",
    "reach_solver",
]

PLAN_MODES = ("discrete", "continuous")
STATUS_PRESELECT = "Preselect_Rejected"
STATUS_FORCE = "Force_Infeasible"
STATUS_UNREACHABLE = "Unreachable"
STATUS_COLLISION = "Collision"
STATUS_PRUNED = "Pruned_By_Bound"
STATUS_SKIPPED = "Not_Evaluated"


def _frozen(value, dtype=float) -> np.ndarray:
    arr = np.array(value, dtype=dtype)
    arr.setflags(write=False)
    return arr


def _vector(owner: str, name: str, value, n: int, unit: str) -> np.ndarray:
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.shape != (n,) or not np.all(np.isfinite(arr)):
        raise ModelError(f"{owner}: {name} must be {n} finite numbers [{unit}], got {value!r}")
    return _frozen(arr)


def _rotation(theta: float) -> np.ndarray:
    c, s = math.cos(theta), math.sin(theta)
    return np.array([[c, -s], [s, c]])


# ---------------------------------------------------------------------------
# descriptions
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class ObjectScenario:
    """One object to grasp: shape, pose, mass properties and loads.

    Parameters
    ----------
    name : str
        Label of the object.
    shape : codesign.objects.Shape
        The boundary, in the shape's own frame.
    pose : array_like (3,)
        Pose ``(dx, dy, θ)`` of the body frame (origin at the centre of mass) in
        the world [m, m, rad].
    mass : float
        Mass [kg].
    inertia : float
        Inertia about the centre of mass [kg·m²].
    centroid : array_like (2,)
        Centre of mass in the shape's frame [m].
    wrench : array_like (3,)
        External force [N] and moment [N·m] on the object, world frame.
    gravity : array_like (2,)
        Gravitational acceleration [m/s²], world frame (zeros: none).
    """

    name: str
    shape: Shape
    pose: np.ndarray
    mass: float
    inertia: float
    centroid: np.ndarray
    wrench: np.ndarray = field(default_factory=lambda: np.zeros(3))
    gravity: np.ndarray = field(default_factory=lambda: np.zeros(2))

    def __post_init__(self):
        owner = f"ObjectScenario {self.name!r}"
        if not isinstance(self.shape, Shape):
            raise ModelError(f"{owner}: shape must be a codesign.objects.Shape, got {self.shape!r}")
        for name, n, unit in (
            ("pose", 3, "m, m, rad"),
            ("centroid", 2, "m"),
            ("wrench", 3, "N, N, N·m"),
            ("gravity", 2, "m/s^2"),
        ):
            object.__setattr__(self, name, _vector(owner, name, getattr(self, name), n, unit))
        for name, unit in (("mass", "kg"), ("inertia", "kg m^2")):
            value = float(getattr(self, name))
            if not (math.isfinite(value) and value > 0):
                raise ModelError(f"{owner}: {name} must be finite and > 0 [{unit}], got {value}")
            object.__setattr__(self, name, value)

    @classmethod
    def from_shape(
        cls, name, shape, pose, *, density=None, mass=None, thickness=1.0, wrench=None, gravity=None
    ) -> ObjectScenario:
        """A uniform prism of ``shape``: give its ``density`` [kg/m³] or its ``mass`` [kg].

        ``thickness`` [m] is the extent normal to the plane; with ``mass`` given the
        inertia is the uniform body's, scaled to that mass.
        """
        if (density is None) == (mass is None):
            raise ModelError(
                f"ObjectScenario {name!r}: give exactly one of density and mass,"
                f" got density={density!r}, mass={mass!r}"
            )
        props = shape.mass_properties(1.0 if density is None else density, thickness)
        m, inertia = props.mass, props.inertia
        if mass is not None:
            if not (math.isfinite(mass) and mass > 0):
                raise ModelError(f"ObjectScenario {name!r}: mass must be > 0 [kg], got {mass!r}")
            inertia, m = inertia * mass / m, float(mass)
        return cls(
            name,
            shape,
            pose,
            m,
            inertia,
            props.centroid,
            np.zeros(3) if wrench is None else wrench,
            np.zeros(2) if gravity is None else gravity,
        )

    def body_wrench(self) -> np.ndarray:
        """External wrench plus weight in the body frame [N, N, N·m] (:mod:`codesign.forces`)."""
        force = _rotation(self.pose[2]).T @ (self.wrench[:2] + self.mass * self.gravity)
        return np.array([force[0], force[1], self.wrench[2]])

    def to_world(self, points, normals) -> tuple[np.ndarray, np.ndarray]:
        """Body-frame points [m] and normals, shape (..., 2), in the world."""
        rot = _rotation(self.pose[2])
        return np.asarray(points) @ rot.T + self.pose[:2], np.asarray(normals) @ rot.T

    def outline(self, n: int) -> tuple[np.ndarray, np.ndarray]:
        """``n`` boundary samples and outward normals in the body frame (clearance test)."""
        b = self.shape.sample(n)
        return b.points - self.centroid, b.normals

    def combination(self, geometry: ContactGeometry, outline, dn, slopes) -> Combination:
        """The NLP's :class:`~codesign.nlp.Combination` of contacts ``geometry`` (body frame)."""
        return Combination(
            geometry, self.pose, self.mass, self.inertia, outline[0], outline[1], dn, slopes,
            wrench=self.wrench, gravity=self.gravity,
        )  # fmt: skip


def _to_body(boundary: Boundary, centroid) -> Boundary:
    c = np.asarray(centroid, dtype=float)
    b = boundary
    return Boundary(b.s, b.points - c, b.normals, b.curvature, b.rho, b.centres - c, b.kind,
                    b.shape_name, "body")  # fmt: skip


def body_boundary(scenario: ObjectScenario, n: int) -> Boundary:
    """``n`` boundary samples uniform in arc length, body frame (origin at the centre of mass)."""
    return _to_body(scenario.shape.sample(n), scenario.centroid)


# ---------------------------------------------------------------------------
# combinations and the force stage
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CombinationSet:
    """Enumerated k-combinations of boundary samples.

    Parameters
    ----------
    indices : ndarray of int, shape (m, k)
        Sample indices; column i goes to pad i.
    kept : ndarray of bool, shape (m,)
        Passed the pre-selection (all True without one).
    reasons : tuple of str, length m
        ``"feasible"`` or why the pre-selection rejected the combination.
    """

    indices: np.ndarray
    kept: np.ndarray
    reasons: tuple

    def __len__(self) -> int:
        return self.indices.shape[0]


def friction_coefficient(problem: GraspProblem) -> float:
    """The NLP's own friction cone as a force ratio: ``force_ratio(slope_max)`` [-].

    The force stage uses exactly the NLP's cone, so it is a relaxation of the
    NLP: every NLP solution is force-stage feasible and Σ|F|² of the force stage
    is a lower bound of the NLP's (used by :mod:`codesign.planning` to prune).
    """
    law = problem.model.contact_law
    return float(min(abs(float(law.force_ratio(problem.slope_max))), law.mu))


def enumerate_combinations(
    boundary: Boundary, k: int, *, ordered: bool = True, preselect=None
) -> CombinationSet:
    """All k-combinations of the boundary's contact candidates.

    Parameters
    ----------
    boundary : Boundary
        Samples in the body frame (origin at the centre of mass).
    k : int
        Contacts per combination (the topology's pads).
    ordered : bool
        Ordered k-tuples of distinct samples (``itertools.permutations``) when
        True, unordered sets (``itertools.combinations``) otherwise.
    preselect : tuple ``(mu_eff, wrench, f_min)``, optional
        Friction coefficient [-], body-frame wrench including gravity [N, N, N·m]
        and least normal force [N] for :func:`codesign.forces.preselect`.
    """
    if isinstance(k, bool) or not isinstance(k, int) or k < 1:
        raise ModelError(f"enumerate_combinations: k must be an integer >= 1, got {k!r}")
    pick = itertools.permutations if ordered else itertools.combinations
    rows = list(pick(boundary.candidates.tolist(), k))
    idx = np.array(rows, dtype=int).reshape(len(rows), k)
    kept = np.ones(len(rows), dtype=bool)
    reasons = ("feasible",) * len(rows)
    if preselect is not None and len(rows):
        mu, wrench, f_min = preselect
        sel = forces.preselect(
            boundary.points[idx], boundary.normals[idx], mu, wrench, f_min=max(f_min, 0.0)
        )
        kept, reasons = np.array(sel.feasible, dtype=bool), tuple(sel.reasons)
    return CombinationSet(_frozen(idx, int), _frozen(kept, bool), tuple(reasons))


@dataclass(frozen=True, eq=False)
class ForceStage:
    """Force distribution and contact loading of every combination (body frame).

    Arrays over the ``m`` combinations of a :class:`CombinationSet`; NaN rows where
    infeasible. ``status``: ``optimal``, ``Preselect_Rejected``, ``infeasible`` or
    ``solver_failed``; ``reason`` says why.

    Parameters
    ----------
    feasible : ndarray of bool (m,)
    status, reason : ndarray of str (m,)
    f_n, f_t : ndarray (m, k)
        Normal and tangential forces [N].
    forces : ndarray (m, k, 2)
        Contact forces on the object [N].
    objective : ndarray (m,)
        Σ|F_i|² [N²].
    dn, slopes : ndarray (m, k)
        Penetrations by the inverse law [m] and loading slopes c [-].
    pad_centres, approach : ndarray (m, k, 2)
        Pad centres [m] and straight approach directions (unit).
    mu_eff : float
        Friction coefficient used [-].
    """

    feasible: np.ndarray
    status: np.ndarray
    reason: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    forces: np.ndarray
    objective: np.ndarray
    dn: np.ndarray
    slopes: np.ndarray
    pad_centres: np.ndarray
    approach: np.ndarray
    mu_eff: float


def force_stage(
    boundary: Boundary, combos: CombinationSet, scenario: ObjectScenario, problem: GraspProblem,
    pad_radii,
) -> ForceStage:  # fmt: skip
    """Batched force distribution (MODEL.md §7 step 2) and contact loading.

    Parameters
    ----------
    boundary : Boundary
        Samples in the body frame.
    combos : CombinationSet
        Combinations; only the kept ones are solved.
    scenario : ObjectScenario
        Loads and pose of the object.
    problem : GraspProblem
        Force limits and friction margin (the NLP's cone, :func:`friction_coefficient`).
    pad_radii : array_like (k,)
        Pad radii [m] for the inverse contact law.
    """
    m, k = combos.indices.shape
    law = problem.model.contact_law
    mu = friction_coefficient(problem)
    out = {
        "f_n": np.full((m, k), np.nan), "f_t": np.full((m, k), np.nan),
        "forces": np.full((m, k, 2), np.nan), "objective": np.full(m, np.nan),
        "dn": np.full((m, k), np.nan), "slopes": np.full((m, k), np.nan),
        "pad_centres": np.full((m, k, 2), np.nan), "approach": np.full((m, k, 2), np.nan),
    }  # fmt: skip
    status = np.full(m, STATUS_PRESELECT, dtype=object)
    reason = np.array(combos.reasons, dtype=object).reshape(m)
    feasible = np.zeros(m, dtype=bool)
    todo = np.flatnonzero(combos.kept)
    if todo.size:
        idx = combos.indices[todo]
        batch = forces.distribute_forces_batch(
            boundary.points[idx], boundary.normals[idx], scenario.body_wrench(), mu,
            problem.f_min, problem.f_max,
        )  # fmt: skip
        status[todo], reason[todo] = batch.status, batch.reason
        feasible[todo] = batch.feasible
        for name in ("f_n", "f_t", "forces", "objective"):
            out[name][todo] = getattr(batch, name)
        for j in todo[batch.feasible]:
            rows = combos.indices[j]
            load = forces.contact_loading(
                law, boundary.points[rows], boundary.normals[rows], boundary.rho[rows],
                pad_radii, out["f_n"][j], out["f_t"][j],
            )  # fmt: skip
            out["dn"][j], out["slopes"][j] = load.dn, load.c
            out["pad_centres"][j], out["approach"][j] = load.pad_centres, load.approach
    return ForceStage(
        _frozen(feasible, bool), _frozen(status, str), _frozen(reason, str),
        **{name: _frozen(v) for name, v in out.items()}, mu_eff=mu,
    )  # fmt: skip


def penetration_bounds(problem: GraspProblem, rho, pad_radii) -> tuple[np.ndarray, np.ndarray]:
    """Penetrations [m] of ``f_n = f_min`` and ``|F| = f_max`` at each contact (no shear)."""
    law = problem.model.contact_law
    R = np.asarray(effective_radius(np.asarray(rho, float), np.asarray(pad_radii, float)))
    lo = np.asarray(law.penetration(R, problem.f_min * np.ones_like(R), 0 * R)[0], float)
    hi = np.asarray(
        law.penetration(R, max(problem.f_min, problem.f_max) * np.ones_like(R), 0 * R)[0]
    )
    return lo.reshape(-1), np.asarray(hi, float).reshape(-1)


def pad_radii(model: GraspModel, dims=None) -> np.ndarray:
    """Pad radii [m] at ``dims`` (default the topology's nominal dimensions)."""
    topo = model.topology
    d = topo.dimension_nominal if dims is None else np.asarray(dims, float)
    fk = model.kinematics.forward(q_g=np.zeros(model.n_g), dims=d)
    return np.array(fk["pad_radii"], dtype=float).ravel()


# ---------------------------------------------------------------------------
# reachability: placements of the pads on the contacts
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class Placements:
    """Pad placements found by :meth:`ReachSolver.search`, best first (distinct).

    Parameters
    ----------
    residual : ndarray (S,)
        Largest pad-centre miss [m].
    clearance : ndarray (S,)
        Least signed distance of the sampled link points from the object [m]
        (support-line test; negative: a link crosses the object).
    q_g, dims, dn : ndarray (S, n_g), (S, n_dims), (S, k)
        Joints [rad or m], dimensions [m] and penetrations [m].
    """

    residual: np.ndarray
    clearance: np.ndarray
    q_g: np.ndarray
    dims: np.ndarray
    dn: np.ndarray


@dataclass(frozen=True, eq=False)
class ReachTask:
    """One placement problem: pads on the contacts ``points``/``normals`` (world, (k, 2)).

    ``dims_lower``/``dims_upper`` [m] and ``dn_lower``/``dn_upper`` [m] bound the
    unknowns, ``dims0``/``dn0`` start them; ``outline`` (points, outward normals,
    world) scores the clearance; ``extra_starts`` are additional joint starts.
    """

    points: np.ndarray
    normals: np.ndarray
    dims_lower: np.ndarray
    dims_upper: np.ndarray
    dims0: np.ndarray
    dn0: np.ndarray
    dn_lower: np.ndarray
    dn_upper: np.ndarray
    outline: tuple | None = None
    extra_starts: tuple = ()


class ReachSolver:
    """Projected Levenberg–Marquardt search for pad placements, batched over starts and tasks.

    Unknowns ``z = (q_g, dims, δn)`` within their boxes; residual
    ``y_cc,i(q_g, dims) − (p_i + (r_i − δn_i) ν_i)`` (world, MODEL.md §2). Unknowns
    with equal bounds stay fixed; unknowns on a bound that the descent pushes out
    are frozen for the step (active set). Joint starts: the topology's nominal
    joints and a grid over the joint ranges (``levels`` per joint; default 4 for
    n_g ≤ 2, 3 for n_g = 3, else 2), plus any extra starts.

    Parameters
    ----------
    model : GraspModel
    levels : int, optional
    iterations : int
        Largest number of LM iterations.
    link_samples : int
        Points per link for the clearance score (a subset of the NLP's 9).
    """

    def __init__(self, model: GraspModel, levels=None, iterations: int = 40, link_samples=5):
        topo = model.topology
        self.model, self.iterations = model, iterations
        ng, nd, k = model.n_g, topo.n_dims, model.k
        self.n_z = ng + nd + k
        q, d, dn = ca.SX.sym("q_g", ng), ca.SX.sym("dims", nd), ca.SX.sym("dn", k)
        p, nu = ca.SX.sym("points", 2 * k), ca.SX.sym("normals", 2 * k)
        fk = model.kinematics.forward(q_g=q, dims=d)
        radii = ca.vec(ca.repmat(ca.reshape(fk["pad_radii"], 1, k), 2, 1))
        res = ca.vec(fk["pad_centres"]) - (p + (radii - ca.vec(ca.repmat(dn.T, 2, 1))) * nu)
        z = ca.vertcat(q, d, dn)
        t = np.linspace(0.0, 1.0, link_samples)
        pts = [(1 - a) * fk["link_start"] + a * fk["link_end"] for a in t] if topo.links else []
        pts = ca.vec(ca.horzcat(*pts)) if pts else ca.SX(0, 1)
        self.n_points = pts.shape[0] // 2
        self._f = ca.Function(
            "reach_residual", [z, p, nu], [res, ca.vec(ca.jacobian(res, z)), pts],
            ["z", "points", "normals"], ["residual", "jacobian", "link_points"],
        )  # fmt: skip
        lo, hi = np.maximum(topo.joint_lower, -math.pi), np.minimum(topo.joint_upper, math.pi)
        levels = levels or (4 if ng <= 2 else 3 if ng == 3 else 2)
        axes = [np.linspace(a, b, levels + 2)[1:-1] for a, b in zip(lo, hi, strict=True)]
        combos = list(itertools.product(*axes))  # [()] for a fixture (no joints)
        grid = np.array(combos, dtype=float).reshape(len(combos), ng)
        starts = np.vstack([np.asarray(topo.q_nominal, float).reshape(1, ng), grid])
        self._starts = starts if ng else starts[:1]
        self._maps: dict[int, ca.Function] = {}

    def _eval(self, z, p, nu):
        """Residuals (S, 2k), Jacobians (S, 2k, n_z) and link points (S, P, 2)."""
        s = z.shape[0]
        size = 1 << max(0, (s - 1).bit_length())  # mapped sizes are powers of two
        if size not in self._maps:
            self._maps[size] = self._f.map(size)
        pad = lambda a: np.vstack([a, np.repeat(a[:1], size - s, axis=0)]).T  # noqa: E731
        r, J, pts = (np.array(v).T[:s] for v in self._maps[size](pad(z), pad(p), pad(nu)))
        return r, J.reshape(s, self.n_z, -1).transpose(0, 2, 1), pts.reshape(s, -1, 2)

    def search(self, task: ReachTask) -> Placements:
        """The placements of one task (see :meth:`search_batch`)."""
        return self.search_batch([task])[0]

    def search_batch(self, tasks) -> list[Placements]:
        """Placements of several tasks in one batched LM run.

        Each result holds the distinct placements (joints 1e-3 apart) ordered by
        residual (to 1e-9 m), then by the largest clearance.
        """
        topo, ng, nd = self.model.topology, self.model.n_g, self.model.topology.n_dims
        rows, lo, hi, z, p, nu = [], [], [], [], [], []
        for t in tasks:
            q0 = np.vstack([self._starts, *[np.reshape(q, (1, ng)) for q in t.extra_starts]])
            a = np.concatenate([topo.joint_lower, t.dims_lower, t.dn_lower])
            b = np.concatenate([topo.joint_upper, t.dims_upper, t.dn_upper])
            rest = np.concatenate([t.dims0, t.dn0])
            n = q0.shape[0]
            rows.append(n)
            lo.append(np.tile(a, (n, 1)))
            hi.append(np.tile(b, (n, 1)))
            z.append(np.clip(np.hstack([q0, np.tile(rest, (n, 1))]), a, b))
            p.append(np.tile(np.ravel(t.points), (n, 1)))
            nu.append(np.tile(np.ravel(t.normals), (n, 1)))
        lo, hi, z, p, nu = (np.vstack(v) for v in (lo, hi, z, p, nu))
        free = hi > lo
        span = np.where(free, hi - lo, 1.0)
        r, J, pts = self._eval(z, p, nu)
        cost, lam = np.sum(r**2, axis=1), np.full(z.shape[0], 1e-3)
        eye = np.eye(self.n_z)
        act = np.arange(z.shape[0])  # starts still iterating
        for _ in range(self.iterations):
            zi, ri, Ji, li = z[act], r[act], J[act], lam[act]
            g = np.einsum("sri,sr->si", Ji, ri)
            # active set: fixed unknowns and those on a bound that the descent pushes out
            at_lo, at_hi = zi <= lo[act] + 1e-12 * span[act], zi >= hi[act] - 1e-12 * span[act]
            move = free[act] & ~((at_lo & (g > 0)) | (at_hi & (g < 0)))
            Jm = Ji * move[:, None, :]
            H = np.einsum("sri,srj->sij", Jm, Jm)
            diag = np.einsum("sii->si", H)
            diag = li[:, None] * (diag + 1e-9 * (1.0 + diag.max(axis=1, keepdims=True)))
            step = np.linalg.solve(H + (diag + ~move)[:, :, None] * eye, (g * move)[..., None])
            z_new = np.clip(zi - step[..., 0], lo[act], hi[act])
            r_new, J_new, pts_new = self._eval(z_new, p[act], nu[act])
            cost_new = np.sum(r_new**2, axis=1)
            ok = cost_new < cost[act]
            upd = act[ok]
            z[upd], r[upd], J[upd], pts[upd], cost[upd] = (
                z_new[ok], r_new[ok], J_new[ok], pts_new[ok], cost_new[ok]
            )  # fmt: skip
            lam[act] = np.clip(np.where(ok, li / 3, li * 4), 1e-12, 1e12)
            act = act[(cost[act] >= 1e-20) & (lam[act] < 1e12)]  # converged to 1e-10 m or stalled
            if not act.size:
                break
        miss = r.reshape(r.shape[0], -1, 2)
        residual = np.max(np.hypot(miss[..., 0], miss[..., 1]), axis=1)
        out, start = [], 0
        for t, n in zip(tasks, rows, strict=True):
            sl = slice(start, start + n)
            start += n
            clear = np.full(n, np.inf)
            if t.outline is not None and self.n_points:
                b, nrm = t.outline
                h = np.einsum("nc,spnc->spn", nrm, pts[sl][:, :, None, :] - b[None, None])
                clear = np.min(np.max(h, axis=2), axis=1)
            res, zz = residual[sl], z[sl]
            keep: list[int] = []
            for i in np.lexsort((-clear, np.round(res, 9))):
                if all(np.max(np.abs(zz[i, :ng] - zz[j, :ng]), initial=0) > 1e-3 for j in keep):
                    keep.append(int(i))
            kk = np.array(keep, dtype=int)
            out.append(Placements(
                _frozen(res[kk]), _frozen(clear[kk]), _frozen(zz[kk, :ng]),
                _frozen(zz[kk, ng : ng + nd]), _frozen(zz[kk, ng + nd :]),
            ))  # fmt: skip
        return out


_REACH: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def reach_solver(nlp: CodesignNLP) -> ReachSolver:
    """The :class:`ReachSolver` of an NLP's model, built once per NLP."""
    if nlp not in _REACH:
        _REACH[nlp] = ReachSolver(nlp.problem.model)
    return _REACH[nlp]


def world_contacts(comb: Combination):
    """Contact points and normals (k, 2) and the outline (points, normals) in the world."""
    rot = _rotation(comb.pose[2])
    points = comb.geometry.points @ rot.T + comb.pose[:2]
    outline = (comb.outline_points @ rot.T + comb.pose[:2], comb.outline_normals @ rot.T)
    return points, comb.geometry.normals @ rot.T, outline


def total_force(result: CodesignResult) -> float:
    """``Σ|F_i|² = Σ (f_n² + f_t²)`` [N²] of a verified grasp."""
    return float(np.sum(np.asarray(result.f_n) ** 2 + np.asarray(result.f_t) ** 2))


# ---------------------------------------------------------------------------
# Algorithm 6.2
# ---------------------------------------------------------------------------


@dataclass(frozen=True)
class PlanOptions:
    """Search options of :class:`Planner` (seed 003's modes).

    Parameters
    ----------
    samples : int
        Boundary samples N.
    mode : {"discrete", "continuous"}
        Samples only, or a local refinement of the positions (module notes).
    preselect : bool
        Geometric and friction-cone pre-selection before the force stage.
    first_feasible : bool
        Stop at the first grasp (in ascending force-stage order) that meets every limit.
    ordered : bool
        Ordered k-tuples (pad i gets the i-th sample).
    attempts : int
        NLP starts (distinct reach placements) per combination.
    reach_tol : float
        Largest pad-placement residual [m] counted as reachable.
    multistart : int
        Continuous mode: how many of the best discrete grasps are refined.
    rounds : int
        Continuous mode: step halvings.
    bound_tol : float
        Relative tolerance of the force lower bound used to stop the search [-].
    max_solves : int, optional
        Cap on NLP solves (the rest stay ``Not_Evaluated``).
    staged : bool
        True: seed 000's algorithm literally — penetrations and slopes fixed at the
        force stage's least-force distribution (a success has its combination's
        least force, so the first success in ascending order is the best). False
        (default): the NLP re-optimises the forces too and also finds stable grasps
        whose least-force distribution is not stabilisable; the force stage's
        ``Σ|F|²`` is still a lower bound, so the search stays exact.
    clearance_slack : float
        When the kinematics are determined (free joints and dimensions ≤ 2k
        closure equations, so the placements are isolated) and every placement's
        links cross the object deeper than ``clearance + clearance_slack`` [m] (plus
        twice the penetration range when the forces are free), the combination is
        recorded as ``Collision`` without an NLP solve.
    local_solves : int
        Continuous mode: most combinations handed to the NLP per pattern round.
    """

    samples: int = 36
    mode: str = "discrete"
    preselect: bool = True
    first_feasible: bool = False
    ordered: bool = True
    attempts: int = 2
    reach_tol: float = 1e-5
    multistart: int = 3
    rounds: int = 3
    bound_tol: float = 1e-6
    max_solves: int | None = None
    staged: bool = False
    clearance_slack: float = 5e-3
    local_solves: int = 3

    def __post_init__(self):
        if self.mode not in PLAN_MODES:
            raise ModelError(f"PlanOptions: mode must be one of {PLAN_MODES}, got {self.mode!r}")
        for name, low in (("samples", 3), ("attempts", 1), ("multistart", 1), ("rounds", 0),
                          ("local_solves", 1)):  # fmt: skip
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ModelError(f"PlanOptions: {name} must be an integer >= {low}, got {value!r}")
        if not self.reach_tol > 0:
            raise ModelError(f"PlanOptions: reach_tol must be > 0 [m], got {self.reach_tol}")
        if not 0 <= self.bound_tol < 1:
            raise ModelError(f"PlanOptions: bound_tol must be in [0, 1), got {self.bound_tol}")


@dataclass(frozen=True, eq=False)
class PlanGrasp:
    """A verified stable grasp.

    Parameters
    ----------
    combination : int
        Row in :attr:`PlanResult.combinations`; -1 for a continuous-mode grasp.
    s : ndarray (k,)
        Arc-length fractions of the contacts [-].
    geometry : ContactGeometry
        Contacts in the body frame.
    total_force : float
        ``Σ|F_i|²`` of the verified grasp [N²].
    force_bound : float
        Force stage's ``Σ|F_i|²`` of the contacts (a lower bound) [N²].
    result : CodesignResult
        The NLP's verified solution (joints, gains, forces, margin, decay rate, point).
    """

    combination: int
    s: np.ndarray
    geometry: ContactGeometry
    total_force: float
    force_bound: float
    result: CodesignResult


@dataclass(frozen=True)
class PlanTimings:
    """Wall times of the stages of one plan [s]."""

    sampling: float
    preselect: float
    force_stage: float
    reach: float
    nlp: float
    continuous: float
    total: float


@dataclass(frozen=True, eq=False)
class PlanResult:
    """Outcome of :meth:`Planner.plan`.

    Parameters
    ----------
    success : bool
        A stable grasp within every limit was found.
    reason : str
        Why not (empty on success).
    best : PlanGrasp or None
        The least-force verified grasp.
    ranking : tuple of PlanGrasp
        Every verified grasp found, by ascending total force.
    combinations : ndarray of int (m, k)
        The enumerated combinations (sample indices per pad).
    status : ndarray of str (m,)
        ``Preselect_Rejected``, ``Force_Infeasible``, ``Unreachable``, IPOPT's status
        (``Solve_Succeeded``, ...), ``Verification_Failed``, ``Pruned_By_Bound`` (its
        force lower bound cannot beat the best grasp) or ``Not_Evaluated``.
    message : ndarray of str (m,)
        Details per combination.
    force_bound, total_force : ndarray (m,)
        Force-stage and verified ``Σ|F_i|²`` [N²] (NaN where none).
    n_solves, n_reach : int
        NLP solves and reach searches done.
    mode : str
        Search mode.
    timings : PlanTimings
    """

    success: bool
    reason: str
    best: PlanGrasp | None
    ranking: tuple
    combinations: np.ndarray
    status: np.ndarray
    message: np.ndarray
    force_bound: np.ndarray
    total_force: np.ndarray
    n_solves: int
    n_reach: int
    mode: str
    timings: PlanTimings


class Planner:
    """Algorithm 6.2 with one NLP built once (the online algorithm).

    Parameters
    ----------
    nlp : CodesignNLP
        The co-design NLP (objective ``forces`` for the seed's least-force choice).
    options : PlanOptions, optional
    """

    _block = 4  # combinations per batched reach search

    def __init__(self, nlp: CodesignNLP, options: PlanOptions | None = None):
        self.nlp, self.options = nlp, PlanOptions() if options is None else options
        self.problem, self.model = nlp.problem, nlp.problem.model
        self.reach = reach_solver(nlp)
        self._ranges: OrderedDict = OrderedDict()  # small LRU caches (online use)
        self._samples: OrderedDict = OrderedDict()
        q, d = ca.SX.sym("q_g", self.model.n_g), ca.SX.sym("dims", self.model.topology.n_dims)
        centres = self.model.kinematics.forward(q_g=q, dims=d)["pad_centres"]
        self._centres = ca.Function("pad_centres", [q, d], [ca.vec(centres)], ["q_g", "dims"],
                                    ["pad_centres"])  # fmt: skip

    def bounds(self, dims, free=(), free_bounds=None) -> tuple[np.ndarray, np.ndarray]:
        """Dimension bounds of a given gripper: ``dims`` fixed except the ``free`` names.

        ``free_bounds`` maps a free name to ``(lower, upper)`` [m] (default the topology's).
        """
        topo = self.model.topology
        lo = _vector("Planner", "dims", dims, topo.n_dims, "m").copy()
        hi = lo.copy()
        for name in free:
            i = topo.dimension_index(name)
            a, b = (free_bounds or {}).get(name, (topo.dimension_lower[i], topo.dimension_upper[i]))
            if not a <= b:
                raise ModelError(f"Planner: free_bounds[{name!r}] must have lower <= upper")
            lo[i], hi[i] = a, b
        return lo, hi

    # ---- cached per gripper / object ----
    def _distance_ranges(self, lo, hi):
        """Pad-pair distance ranges [m] over joints and free dims, or None (not applicable)."""
        key = (lo.tobytes(), hi.tobytes())
        if key in self._ranges:
            return self._ranges[key]
        model, topo = self.model, self.model.topology
        ng, k, free = model.n_g, model.k, np.flatnonzero(hi > lo)
        out = None
        same_radii = np.allclose(pad_radii(model, lo), pad_radii(model, hi))
        if k >= 2 and ng <= 3 and free.size <= 4 and same_radii:
            levels = (41, 41, 15)[ng - 1] if ng else 1
            axes = [np.linspace(max(a, -math.pi), min(b, math.pi), levels)
                    for a, b in zip(topo.joint_lower, topo.joint_upper, strict=True)]  # fmt: skip
            q = np.array(list(itertools.product(*axes))).reshape(-1, ng)
            d_axes = [np.linspace(lo[i], hi[i], 3) if i in free else [lo[i]]
                      for i in range(topo.n_dims)]  # fmt: skip
            d = np.array(list(itertools.product(*d_axes)))
            qq, dd = np.repeat(q, len(d), axis=0), np.tile(d, (len(q), 1))
            c = np.array(self._centres.map(len(qq))(qq.T, dd.T)).T.reshape(len(q), len(d), k, 2)
            pairs = list(itertools.combinations(range(k), 2))
            dist = np.stack([np.linalg.norm(c[:, :, a] - c[:, :, b], axis=-1) for a, b in pairs])
            grid = dist.reshape(len(pairs), *([levels] * ng), len(d))
            err = np.zeros(len(pairs))
            for ax in range(1, ng + 1):  # half the largest step between grid neighbours
                err = np.maximum(err, 0.5 * np.max(np.abs(np.diff(grid, axis=ax)), axis=tuple(
                    range(1, grid.ndim))))  # fmt: skip
            flat = dist.reshape(len(pairs), -1)
            out = (pairs, flat.min(axis=1) - err - 1e-6, flat.max(axis=1) + err + 1e-6)
        self._ranges[key] = out
        if len(self._ranges) > 16:
            self._ranges.popitem(last=False)
        return out

    def _boundary(self, scenario: ObjectScenario, n: int):
        key = (id(scenario), n)
        if key not in self._samples:
            self._samples[key] = (
                scenario,  # keeps id(scenario) alive while cached
                body_boundary(scenario, n),
                scenario.outline(self.problem.outline_samples),
            )
        self._samples.move_to_end(key)
        if len(self._samples) > 8:
            self._samples.popitem(last=False)
        return self._samples[key][1:]

    # ---- one combination ----
    def _reach(self, combs, lo, hi, dn_lo, dn_hi, count, clock) -> list:
        """Placements of several combinations in one batched search (staged: δn fixed)."""
        tasks = []
        for comb, a, b in zip(combs, dn_lo, dn_hi, strict=True):
            points, normals, outline = world_contacts(comb)
            a, b = (comb.dn, comb.dn) if self.options.staged else (a, b)
            tasks.append(
                ReachTask(points, normals, lo, hi, 0.5 * (lo + hi), comb.dn, a, b, outline)
            )
        start = time.perf_counter()
        found = self.reach.search_batch(tasks)
        clock["reach"] += time.perf_counter() - start
        count["reach"] += len(tasks)
        return found

    def _solve(self, comb, found: Placements, lo, hi, dn_lo, dn_hi, count, clock):
        """Reachability verdict, then the NLP from the best placements."""
        opt = self.options
        best = float(found.residual[0]) if found.residual.size else math.inf
        if not best <= opt.reach_tol:
            return None, STATUS_UNREACHABLE, f"closest pad placement misses by {best * 1e3:.3g} mm"
        ok = found.residual <= opt.reach_tol
        n_free = int(np.sum(hi > lo)) + self.model.n_g  # penetrations: in the slack
        slack = opt.clearance_slack + (0.0 if opt.staged else 2.0 * float(np.max(np.ptp(
            [dn_lo, dn_hi], axis=0))))  # fmt: skip
        deepest = float(np.max(found.clearance[ok]))
        if n_free <= 2 * self.model.k and deepest < self.problem.clearance - slack:
            return (
                None,
                STATUS_COLLISION,
                (f"every placement has a link {-deepest * 1e3:.3g} mm inside the object"),
            )
        result = None
        for a in range(min(opt.attempts, int(np.sum(ok)))):
            start = time.perf_counter()
            result = self.nlp.solve(replace(comb, dn=found.dn[a]), lo, hi, dims0=found.dims[a],
                                    q_g0=found.q_g[a], staged=opt.staged)  # fmt: skip
            clock["nlp"] += time.perf_counter() - start
            count["solves"] += 1
            if result.success:
                break
        return result, result.status, result.message

    def _search(self, b, idx, order, fs, scenario, outline, lo, hi, dn_lo, dn_hi, count, clock,
                status=None, message=None, first=False, keep=1, best_force=math.inf,
                limit=None):  # fmt: skip
        """Solve ``order`` (ascending force bound) while a bound can still enter the best ``keep``.

        Returns the verified grasps; fills ``status``/``message`` when given.
        """
        opt, found, grasps, top = self.options, {}, [], [best_force]
        status = np.full(len(fs.feasible), "", dtype=object) if status is None else status
        message = np.full(len(fs.feasible), "", dtype=object) if message is None else message
        for pos, j in enumerate(order):
            if len(top) >= keep and fs.objective[j] >= top[keep - 1] * (1 - opt.bound_tol):
                status[order[pos:]] = STATUS_PRUNED
                message[order[pos:]] = "force lower bound >= the best verified grasp"
                break
            if opt.max_solves is not None and count["solves"] >= opt.max_solves:
                message[order[pos:]] = "max_solves reached"
                break
            if limit is not None and pos >= limit:
                message[order[pos:]] = "local solve limit reached"
                break
            if j not in found:
                block = order[pos : pos + self._block]
                combs = [scenario.combination(ContactGeometry.from_boundary(b, idx[i]), outline,
                                              fs.dn[i], fs.slopes[i]) for i in block]  # fmt: skip
                places = self._reach(combs, lo, hi, dn_lo[block], dn_hi[block], count, clock)
                found.update(zip(block.tolist(), zip(combs, places, strict=True), strict=True))
            comb, place = found.pop(int(j))
            result, status[j], message[j] = self._solve(comb, place, lo, hi, dn_lo[j], dn_hi[j],
                                                        count, clock)  # fmt: skip
            if result is not None and result.success:
                grasp = PlanGrasp(int(j), _frozen(b.s[idx[j]]), comb.geometry,
                                  total_force(result), float(fs.objective[j]), result)  # fmt: skip
                grasps.append(grasp)
                top = sorted([*top, grasp.total_force])
                if first:
                    message[order[pos + 1 :]] = "stopped at the first feasible grasp"
                    break
        return grasps

    def _bounds_for(self, rho, radii):
        lo, hi = penetration_bounds(
            self.problem, rho.ravel(), np.broadcast_to(radii, rho.shape).ravel()
        )
        return lo.reshape(rho.shape), hi.reshape(rho.shape)

    def _preselect(self, b, idx, lo, hi, radii, dn_lo, dn_hi, scenario):
        """Mask and reasons of the geometric and friction-cone pre-selection."""
        m = idx.shape[0]
        kept, reasons = np.ones(m, dtype=bool), np.full(m, "feasible", dtype=object)
        ranges = self._distance_ranges(lo, hi)
        if ranges is not None:
            pairs, d_min, d_max = ranges
            mid = 0.5 * (dn_lo + dn_hi)
            centres = b.points[idx] + (radii - mid)[..., None] * b.normals[idx]
            for p, (a, c) in enumerate(pairs):
                need = np.linalg.norm(centres[:, a] - centres[:, c], axis=1)
                slack = 0.5 * ((dn_hi - dn_lo)[:, a] + (dn_hi - dn_lo)[:, c])
                bad = kept & ((need + slack < d_min[p]) | (need - slack > d_max[p]))
                kept &= ~bad
                reasons[bad] = (
                    f"the gripper cannot place pads {a} and {c} at that distance (its range:"
                    f" [{d_min[p]:.4g}, {d_max[p]:.4g}] m)"
                )
        rows = np.flatnonzero(kept)
        if rows.size:
            sel = forces.preselect(b.points[idx[rows]], b.normals[idx[rows]],
                                   friction_coefficient(self.problem), scenario.body_wrench(),
                                   f_min=self.problem.f_min)  # fmt: skip
            kept[rows] = sel.feasible
            reasons[rows] = np.array(sel.reasons, dtype=object)
        return kept, reasons

    def plan(self, scenario: ObjectScenario, dims, free=(), free_bounds=None) -> PlanResult:
        """Plan the least-force stable grasp of ``scenario`` with the gripper ``dims``.

        Parameters
        ----------
        scenario : ObjectScenario
            The object (pose from perception), its mass and loads.
        dims : array_like (n_dims,)
            The gripper's dimensions [m].
        free : sequence of str
            Dimension names left free for the NLP (e.g. ``("base_x", "base_y")``).
        free_bounds : mapping, optional
            ``name -> (lower, upper)`` [m] of the free dimensions.

        Returns
        -------
        PlanResult
            Never raises for an infeasible task: ``success`` is False and ``reason``
            says why.
        """
        opt, model, problem = self.options, self.model, self.problem
        t_all = time.perf_counter()
        clock = dict.fromkeys(("sampling", "preselect", "force_stage", "reach", "nlp"), 0.0)
        count = {"reach": 0, "solves": 0}
        lo, hi = self.bounds(dims, free, free_bounds)
        start = time.perf_counter()
        b, outline = self._boundary(scenario, opt.samples)
        combos = enumerate_combinations(b, model.k, ordered=opt.ordered)
        idx, m = combos.indices, len(combos)
        radii = pad_radii(model, 0.5 * (lo + hi))
        dn_lo, dn_hi = self._bounds_for(b.rho[idx], radii)
        clock["sampling"] = time.perf_counter() - start
        status = np.full(m, STATUS_SKIPPED, dtype=object)
        message = np.full(m, "", dtype=object)
        kept, reasons = np.ones(m, dtype=bool), np.full(m, "feasible", dtype=object)
        if opt.preselect and m and problem.f_min <= problem.f_max:  # else: say f_min > f_max
            start = time.perf_counter()
            kept, reasons = self._preselect(b, idx, lo, hi, radii, dn_lo, dn_hi, scenario)
            clock["preselect"] = time.perf_counter() - start
        status[~kept], message[~kept] = STATUS_PRESELECT, reasons[~kept]
        start = time.perf_counter()
        fs = force_stage(b, CombinationSet(idx, kept, tuple(reasons)), scenario, problem, radii)
        clock["force_stage"] = time.perf_counter() - start
        bad = kept & ~fs.feasible
        status[bad], message[bad] = STATUS_FORCE, fs.reason[bad]
        order = np.flatnonzero(fs.feasible)
        order = order[np.argsort(fs.objective[order], kind="stable")]
        keep = opt.multistart if opt.mode == "continuous" and not opt.first_feasible else 1
        grasps = self._search(b, idx, order, fs, scenario, outline, lo, hi, dn_lo, dn_hi,
                              count, clock, status, message, opt.first_feasible, keep)  # fmt: skip
        forces_found = np.full(m, np.nan)
        for g in grasps:
            forces_found[g.combination] = g.total_force
        start = time.perf_counter()
        if opt.mode == "continuous" and grasps:
            seeds = sorted(grasps, key=lambda g: g.total_force)
            seeds = seeds[: 1 if opt.first_feasible else opt.multistart]
            for seed in seeds:
                grasps += self._refine(scenario, seed, lo, hi, radii, outline, count, clock)
        t_cont = time.perf_counter() - start
        ranking = tuple(sorted(grasps, key=lambda g: g.total_force))
        best = ranking[0] if ranking else None
        return PlanResult(
            success=best is not None,
            reason="" if best is not None else _why(status, message),
            best=best, ranking=ranking, combinations=idx, status=_frozen(status, str),
            message=_frozen(message, str), force_bound=fs.objective,
            total_force=_frozen(forces_found), n_solves=count["solves"],
            n_reach=count["reach"], mode=opt.mode,
            timings=PlanTimings(**clock, continuous=t_cont, total=time.perf_counter() - t_all),
        )  # fmt: skip

    def _refine(self, scenario, seed, lo, hi, radii, outline, count, clock) -> list[PlanGrasp]:
        """Continuous mode: pattern search of the arc-length positions around ``seed``."""
        opt, k = self.options, self.model.k
        steps = np.array([o for o in itertools.product((-1.0, 0.0, 1.0), repeat=k) if any(o)])
        centre, best_force, h = np.array(seed.s), seed.total_force, 0.5 / opt.samples
        found = []
        for _ in range(opt.rounds):
            s = np.mod(centre + h * steps, 1.0)
            b = _to_body(scenario.shape.point_at(s.ravel()), scenario.centroid)
            idx = np.arange(s.size).reshape(s.shape)
            valid = np.all(np.isin(b.kind[idx], ("curved", "flat")), axis=1)
            combos = CombinationSet(idx, valid, tuple("feasible" if v else "not a contact candidate"
                                                      for v in valid))  # fmt: skip
            fs = force_stage(b, combos, scenario, self.problem, radii)
            dn_lo, dn_hi = self._bounds_for(b.rho[idx], radii)
            order = np.flatnonzero(fs.feasible)
            order = order[np.argsort(fs.objective[order], kind="stable")]
            better = self._search(b, idx, order, fs, scenario, outline, lo, hi, dn_lo, dn_hi,
                                  count, clock, first=True, best_force=best_force,
                                  limit=opt.local_solves)  # fmt: skip
            for g in better:  # first improvement: move the centre there
                best_force, centre = g.total_force, s[g.combination]
                found.append(replace(g, combination=-1))
            h *= 0.5
        return found


def _why(status: np.ndarray, message: np.ndarray) -> str:
    """A one-line account of why no combination gave a grasp."""
    if status.size == 0:
        return "the boundary has no contact candidates for k pads"
    parts = []
    for st, n in Counter(status.tolist()).most_common():
        rows = np.flatnonzero(status == st)
        common = [m for m, _ in Counter(message[rows].tolist()).most_common(2) if m]
        parts.append(f"{n} {st}" + (f" ({'; '.join(common)})" if common else ""))
    return "no stable grasp within the limits: " + "; ".join(parts)


def plan_grasp(nlp: CodesignNLP, scenario: ObjectScenario, dims, free=(), free_bounds=None,
               options: PlanOptions | None = None) -> PlanResult:  # fmt: skip
    """One-shot :meth:`Planner.plan` (build a :class:`Planner` to plan repeatedly)."""
    return Planner(nlp, options).plan(scenario, dims, free, free_bounds)
