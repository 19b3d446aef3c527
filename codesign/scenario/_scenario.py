"""Object scenarios, body-frame boundaries, k-combinations and the force stage
(private; re-exported by :mod:`codesign.scenario`).

Import convention::

    import codesign as cds
    from codesign.scenario import ObjectScenario, enumerate_combinations, force_stage
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass, field

import numpy as np

from codesign import forces
from codesign._util import frozen, rotation, vector
from codesign.contact import effective_radius
from codesign.errors import ModelError
from codesign.model import ContactGeometry, GraspModel
from codesign.nlp import Combination, GraspProblem
from codesign.objects import Boundary, Shape

STATUS_PRESELECT = "Preselect_Rejected"
STATUS_FORCE = "Force_Infeasible"
STATUS_UNREACHABLE = "Unreachable"
STATUS_COLLISION = "Collision"
STATUS_PRUNED = "Pruned_By_Bound"
STATUS_SKIPPED = "Not_Evaluated"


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
            object.__setattr__(self, name, vector(owner, name, getattr(self, name), n, unit))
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
        force = rotation(self.pose[2]).T @ (self.wrench[:2] + self.mass * self.gravity)
        return np.array([force[0], force[1], self.wrench[2]])

    def to_world(self, points, normals) -> tuple[np.ndarray, np.ndarray]:
        """Body-frame points [m] and normals, shape (..., 2), in the world."""
        rot = rotation(self.pose[2])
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
    return CombinationSet(frozen(idx, int), frozen(kept, bool), tuple(reasons))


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
    """Batched force distribution (docs/theory/codesign.rst step 2) and contact loading.

    Parameters
    ----------
    boundary : Boundary
        Samples in the body frame.
    combos : CombinationSet
        Combinations; only the kept ones are solved.
    scenario : ObjectScenario
        Loads and pose of the object.
    problem : GraspProblem
        Force limits and friction margin (the NLP's cone,
        :meth:`~codesign.nlp.GraspProblem.friction_cone`).
    pad_radii : array_like (k,)
        Pad radii [m] for the inverse contact law.
    """
    m, k = combos.indices.shape
    law = problem.model.contact_law
    mu = problem.friction_cone()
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
        ok = todo[batch.feasible]
        if ok.size:  # penetrations, slopes and approach paths of every feasible row at once
            rows = combos.indices[ok]
            load = forces.contact_loading(
                law, boundary.points[rows], boundary.normals[rows], boundary.rho[rows],
                np.broadcast_to(pad_radii, rows.shape), out["f_n"][ok], out["f_t"][ok],
            )  # fmt: skip
            out["dn"][ok], out["slopes"][ok] = load.dn, load.c
            out["pad_centres"][ok], out["approach"][ok] = load.pad_centres, load.approach
    return ForceStage(
        frozen(feasible, bool), frozen(status, str), frozen(reason, str),
        **{name: frozen(v) for name, v in out.items()}, mu_eff=mu,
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
