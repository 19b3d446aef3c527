"""Grasp regions of a given gripper: feasibility over the two contact positions (Bloss, 1993)
(private; re-exported by :mod:`codesign.planning`).

For a two-pad gripper (k = 2) whose dimensions are given (some may be left
free, e.g. the palm position), every ordered pair ``(i, j)`` of ``N`` boundary
samples — pad 1 at arc-length fraction ``s₁ = s[i]``, pad 2 at ``s₂ = s[j]`` —
goes through the steps of Algorithm 6.2 (:mod:`codesign.planning`) without any
pruning: the optional pre-selection, the force stage (least ``Σ|F_i|²`` inside
the NLP's friction cones and force bounds), the batched reach search (a pair it
cannot reach is ``Unreachable`` and costs no NLP solve) and the co-design NLP
with the fixed dimensions as equal bounds. A cell is *feasible* when the NLP
succeeded, i.e. IPOPT converged and the numeric re-verification from the model
passed (:meth:`codesign.nlp.CodesignNLP.solve`).

The feasible mask on the torus ``[0, 1)²`` is split into connected regions
(:func:`codesign.maps.stable_regions`, periodic both ways) and its projections
(the ``s₁`` with any feasible partner ``s₂``, and likewise ``s₂``) into arcs
(:func:`codesign.maps.stable_arcs`): regions, not isolated points, so that a
grasp can tolerate a placement error.

Statuses per cell: ``Same_Sample`` (the diagonal ``i = j``),
``Not_A_Candidate`` (a corner or concave sample), ``Preselect_Rejected``,
``Force_Infeasible``, ``Unreachable``, ``Collision``, IPOPT's return status
(``Solve_Succeeded`` on the feasible cells) or ``Verification_Failed``; the
``message`` says why. ``margin`` and ``decay_rate`` are those of the NLP's last
attempt (NaN where no NLP was solved); they are the *best* margin when the NLP
was built with ``objective="max_margin"``.

Import convention::

    import codesign as cds
    gmap = cds.planning.grasp_region_map(nlp, scenario, dims, free=("palm_x", "palm_y"))
    gmap.regions.regions[0].size, gmap.arcs1[0].midpoint
    cds.results.append_region_map("results/plan.h5", "apple_regions", gmap)
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from codesign._util import frozen
from codesign.errors import ModelError
from codesign.maps import Arc, RegionMap, stable_arcs, stable_regions
from codesign.nlp import CodesignNLP
from codesign.planning._planner import Planner, PlanOptions
from codesign.scenario import ObjectScenario

__all__ = ["GraspRegionMap", "RegionTimings", "grasp_region_map"]

STATUS_SAME = "Same_Sample"
STATUS_NOT_CANDIDATE = "Not_A_Candidate"
STATUS_PRESELECT = "Preselect_Rejected"
STATUS_FORCE = "Force_Infeasible"
AXES = ("s1", "s2")

_BLOCK = 32  # pairs per batched reach search


@dataclass(frozen=True)
class RegionTimings:
    """Wall times of the stages of one :func:`grasp_region_map` [s]."""

    sampling: float
    preselect: float
    force_stage: float
    reach: float
    nlp: float
    regions: float
    total: float


@dataclass(frozen=True, eq=False)
class GraspRegionMap:
    """Feasibility and margin of a given gripper over the contact positions ``(s₁, s₂)``.

    Attributes
    ----------
    s : ndarray (N,)
        Arc-length fractions of the boundary samples [-] (both axes).
    feasible : ndarray of bool (N, N)
        ``[i, j]``: pad 1 at ``s[i]`` and pad 2 at ``s[j]`` is a verified stable grasp.
    margin : ndarray (N, N)
        Criterion margin of the NLP's solution [-] (NaN where no NLP was solved).
    decay_rate : ndarray (N, N)
        ``−max Re λ(A)`` of the NLP's solution [1/s] (NaN where no NLP was solved).
    total_force : ndarray (N, N)
        ``Σ|F_i|²`` of the feasible grasps [N²] (NaN elsewhere).
    force_bound : ndarray (N, N)
        Force stage's least ``Σ|F_i|²`` [N²] (NaN where force-infeasible).
    status, message : ndarray of str (N, N)
        Outcome per cell and why (module notes).
    regions : codesign.maps.RegionMap
        Connected components of ``feasible`` on the torus (periodic both ways).
    arcs1, arcs2 : tuple of codesign.maps.Arc
        Contiguous runs of the ``s₁`` (``s₂``) values with at least one feasible partner.
    object_name : str
        The scenario's name.
    dims_lower, dims_upper : ndarray (n_dims,)
        Dimension bounds of the solves [m] (equal except the free dimensions).
    dimension_names : tuple of str
    objective : str
        The NLP's objective (``"max_margin"``: ``margin`` is the best margin).
    n_solves, n_reach : int
        NLP solves and reach searches done.
    timings : RegionTimings
    """

    s: np.ndarray
    feasible: np.ndarray
    margin: np.ndarray
    decay_rate: np.ndarray
    total_force: np.ndarray
    force_bound: np.ndarray
    status: np.ndarray
    message: np.ndarray
    regions: RegionMap
    arcs1: tuple[Arc, ...]
    arcs2: tuple[Arc, ...]
    object_name: str
    dims_lower: np.ndarray
    dims_upper: np.ndarray
    dimension_names: tuple[str, ...]
    objective: str
    n_solves: int
    n_reach: int
    timings: RegionTimings

    @property
    def feasible1(self) -> np.ndarray:
        """``s₁`` samples with any feasible partner (N,) (the mask of :attr:`arcs1`)."""
        return self.feasible.any(axis=1)

    @property
    def feasible2(self) -> np.ndarray:
        """``s₂`` samples with any feasible partner (N,) (the mask of :attr:`arcs2`)."""
        return self.feasible.any(axis=0)

    def to_dataset(self):
        """An ``xarray.Dataset`` with units and axes ``("s1", "s2")`` for ``/regions/<name>``.

        The coordinates ``s1`` and ``s2`` are the axes (dimension scales); every
        data variable lies on them. Arcs and regions are summarised in ``attrs``
        (``arcs1_lower``, ``arcs1_upper``, ``arcs1_extent``, ``arcs1_midpoint``,
        likewise ``arcs2_*``; ``region_size``, ``region_fraction``,
        ``region_interior_s1``, ``region_interior_s2``).
        """
        import xarray as xr

        grid = AXES
        coords = {"s1": ("s1", self.s, {"units": "1"}), "s2": ("s2", self.s, {"units": "1"})}
        arrays = {
            name: (dims, data, {"units": units})
            for name, data, units, dims in (
                ("feasible", self.feasible, "1", grid),
                ("margin", self.margin, "1", grid),
                ("decay_rate", self.decay_rate, "1/s", grid),
                ("total_force", self.total_force, "N^2", grid),
                ("force_bound", self.force_bound, "N^2", grid),
                ("status", self.status, "", grid),
                ("message", self.message, "", grid),
                ("region", self.regions.labels, "1", grid),
                ("s1_feasible", self.feasible1, "1", ("s1",)),
                ("s2_feasible", self.feasible2, "1", ("s2",)),
            )
        }
        attrs: dict[str, Any] = {
            "kind": "grasp_regions",
            "axes": AXES,
            "label": f"grasp regions of {self.object_name}",
            "object": self.object_name,
            "objective": self.objective,
            "dimension_names": self.dimension_names,
            "dims_lower": self.dims_lower,
            "dims_upper": self.dims_upper,
            "periodic": tuple(int(p) for p in self.regions.periodic),
            "n_regions": len(self.regions.regions),
            "n_solves": self.n_solves,
        }
        for key, arcs in (("arcs1", self.arcs1), ("arcs2", self.arcs2)):
            for field in ("lower", "upper", "extent", "midpoint"):
                attrs[f"{key}_{field}"] = np.array([getattr(a, field) for a in arcs], float)
        regs = self.regions.regions
        attrs["region_size"] = np.array([r.size for r in regs], dtype=np.int64)
        attrs["region_fraction"] = np.array([r.fraction for r in regs], dtype=float)
        attrs["region_interior_s1"] = np.array([self.s[r.interior_cell[0]] for r in regs], float)
        attrs["region_interior_s2"] = np.array([self.s[r.interior_cell[1]] for r in regs], float)
        return xr.Dataset(arrays, coords=coords, attrs=attrs)


def grasp_region_map(
    nlp: CodesignNLP,
    scenario: ObjectScenario,
    dims,
    free=(),
    free_bounds=None,
    samples: int = 24,
    *,
    preselect: bool = True,
    attempts: int = 2,
    reach_tol: float = 1e-5,
    policy=None,
) -> GraspRegionMap:
    """Evaluate every ordered pair of ``samples`` contact positions for a given two-pad gripper.

    Parameters
    ----------
    nlp : CodesignNLP
        The co-design NLP (built once; ``objective="max_margin"`` for the best margin).
    scenario : ObjectScenario
        The object, its pose, mass and loads.
    dims : array_like (n_dims,)
        The gripper's dimensions [m].
    free : sequence of str
        Dimension names left free (e.g. ``("palm_x", "palm_y")``).
    free_bounds : mapping, optional
        ``name -> (lower, upper)`` [m] of the free dimensions (default the topology's).
    samples : int
        Boundary samples N, uniform in arc length (N ≥ 3).
    preselect : bool
        Run the planner's cheap necessary tests (pad distances, friction cones) first.
    attempts : int
        NLP starts (distinct reach placements) per pair.
    reach_tol : float
        Largest pad-placement residual counted as reachable [m].
    policy : SolvePolicy, optional
        The attempt policy of each pair (:attr:`PlanOptions.policy`): pass the
        study's, so that a pair the run found feasible is solved the same way here.

    Returns
    -------
    GraspRegionMap

    Raises
    ------
    codesign.errors.ModelError
        If the gripper does not have exactly two pads, or an option is out of range.
    """
    t_all = time.perf_counter()
    model = nlp.problem.model
    if model.k != 2:
        raise ModelError(
            f"grasp_region_map: the gripper must have k = 2 pads (a map over s1, s2),"
            f" got k = {model.k} ({model.topology.name})"
        )
    if isinstance(samples, bool) or not isinstance(samples, int | np.integer) or samples < 3:
        raise ModelError(f"grasp_region_map: samples must be an integer >= 3, got {samples!r}")
    samples = int(samples)
    options = PlanOptions(samples=samples, preselect=preselect, attempts=attempts,
                          reach_tol=reach_tol, policy=policy)  # fmt: skip
    planner = Planner(nlp, options)
    clock = {"reach": 0.0, "nlp": 0.0}
    count = {"reach": 0, "solves": 0}

    # ---- samples, pre-selection and force stage (Algorithm 6.2's own steps) ----
    cands = planner.candidates(scenario, dims, free, free_bounds)
    b, idx, m = cands.boundary, cands.indices, len(cands.indices)
    lo, hi = cands.dims_lower, cands.dims_upper
    shape = (samples, samples)
    status = np.full(shape, STATUS_NOT_CANDIDATE, dtype=object)
    message = np.full(shape, "a sample is not a contact candidate (corner or concave)", object)
    np.fill_diagonal(status, STATUS_SAME)
    np.fill_diagonal(message, "both pads on the same sample")
    margin, decay = np.full(shape, np.nan), np.full(shape, np.nan)
    forces_found, bound = np.full(shape, np.nan), np.full(shape, np.nan)
    feasible = np.zeros(shape, dtype=bool)
    rows, cols = (idx[:, 0], idx[:, 1]) if m else (np.zeros(0, int), np.zeros(0, int))
    pair_status = np.array(cands.status, dtype=object)
    pair_message = np.array(cands.message, dtype=object)
    bound[rows, cols] = cands.forces.objective

    # ---- reach search and NLP, every force-feasible pair (no pruning) ----
    todo = np.flatnonzero(cands.forces.feasible)
    for step in planner.evaluate(scenario, cands, todo, count=count, clock=clock, block=_BLOCK):
        p, result = step.row, step.result
        pair_status[p], pair_message[p] = step.status, step.message
        if result is None:
            continue
        i, j = rows[p], cols[p]
        margin[i, j], decay[i, j] = float(result.margin), float(result.decay_rate)
        if result.success:
            feasible[i, j] = True
            forces_found[i, j] = float(np.sum(np.square(result.f_n) + np.square(result.f_t)))
    status[rows, cols], message[rows, cols] = pair_status, pair_message

    # ---- regions and arcs ----
    start = time.perf_counter()
    regions = stable_regions(feasible, periodic=(True, True))
    arcs1 = stable_arcs(b.s, feasible.any(axis=1))
    arcs2 = stable_arcs(b.s, feasible.any(axis=0))
    t_regions = time.perf_counter() - start
    topo = model.topology
    return GraspRegionMap(
        s=frozen(b.s), feasible=frozen(feasible, bool), margin=frozen(margin),
        decay_rate=frozen(decay), total_force=frozen(forces_found), force_bound=frozen(bound),
        status=frozen(status.astype(str), str), message=frozen(message.astype(str), str),
        regions=regions, arcs1=arcs1, arcs2=arcs2, object_name=str(scenario.name),
        dims_lower=frozen(lo), dims_upper=frozen(hi),
        dimension_names=tuple(topo.dimension_names), objective=str(nlp.options.objective),
        n_solves=count["solves"], n_reach=count["reach"],
        timings=RegionTimings(*cands.timings, clock["reach"], clock["nlp"], regions=t_regions,
                              total=time.perf_counter() - t_all),
    )  # fmt: skip
