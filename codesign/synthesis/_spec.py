"""The synthesis description: :class:`SynthesisSpec`, :class:`SynthesisUnit` and
:class:`CellRecord` (private; re-exported by :mod:`codesign.synthesis`).

Import convention::

    import codesign as cds
    from codesign.synthesis import SynthesisSpec, run_synthesis
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field
from functools import partial

import numpy as np

from codesign._util import frozen, vector
from codesign.contact import ContactLaw
from codesign.errors import ModelError
from codesign.kinematics import Topology
from codesign.model import GraspModel
from codesign.nlp import GraspProblem, NLPOptions, SolvePolicy
from codesign.scenario import ObjectScenario


@dataclass(frozen=True, eq=False)
class SynthesisSpec:
    """Everything Algorithm 6.1 needs, frozen and picklable (workers rebuild from it).

    Parameters
    ----------
    topology : Topology
        The gripper topology (k = its number of pads).
    contact_law : ContactLaw
        Material of every contact.
    scenarios : sequence of ObjectScenario
        The objects; one design must serve all of them.
    f_min, f_max : float
        Least normal and greatest total force per contact [N].
    gain_lower, gain_upper : sequence of float
        Finite gain bounds (see :class:`codesign.nlp.GraspProblem`).
    controller : str
        PD structure (``scalar``, ``diagonal``, ``full``).
    friction_margin, torque_limits, clearance, outline_samples, link_samples
        As in :class:`codesign.nlp.GraspProblem` ([-], [N·m or N], [m], count, count).
    options : NLPOptions
        Stability mode, objective, ω0 and IPOPT options of the per-cell NLP.
    dims_lower, dims_upper : sequence of float, optional
        Dimension bounds [m]; default the topology's. Equal bounds fix a dimension.
    cells : sequence of int, optional
        Number of grid cells per dimension (default 1 each).
    samples : int
        Boundary samples N per object.
    k : int, optional
        Contacts per combination; must equal the topology's pads (default).
    ordered : bool
        Enumerate ordered k-tuples (pad i gets the i-th sample); see module notes.
    preselect : bool
        Reject combinations that cannot balance the load in the friction cones
        (:func:`codesign.forces.preselect`) before the force stage.
    chunk_size : int
        Combinations per work unit.
    policy : SolvePolicy
        How each (combination, cell) is solved: attempts (distinct reach placements
        tried in turn) and their iteration limits, the statuses that earn a retry,
        the geometry screen and the stall rule (:class:`codesign.nlp.SolvePolicy`).
    reach_tol : float
        Largest pad-placement residual [m] accepted as reachable.
    refine : bool
        Refine the best cell with the multi-scenario NLP.
    refine_per_object : int
        Feasible combinations per object (best margins first) in the refinement.
    share_gains : bool
        The refinement shares the gains across scenarios (one controller).
    placement : tuple of str
        Dimensions that place the gripper per object (e.g. the palm's height): the
        refinement shares every other dimension and lets these differ per object,
        within the cell's bounds.
    simulate : bool
        Check every refined scenario by the nonlinear simulation.
    """

    topology: Topology
    contact_law: ContactLaw
    scenarios: tuple
    f_min: float
    f_max: float
    gain_lower: tuple
    gain_upper: tuple
    controller: str = "scalar"
    friction_margin: float = 0.9
    torque_limits: tuple | None = None
    clearance: float = 0.0
    outline_samples: int = 32
    link_samples: int = 9
    options: NLPOptions = field(default_factory=NLPOptions)
    dims_lower: tuple | None = None
    dims_upper: tuple | None = None
    cells: tuple | None = None
    samples: int = 36
    k: int | None = None
    ordered: bool = True
    preselect: bool = True
    chunk_size: int = 16
    policy: SolvePolicy = field(default_factory=SolvePolicy)
    reach_tol: float = 1e-5
    refine: bool = True
    refine_per_object: int = 3
    share_gains: bool = True
    placement: tuple = ()
    simulate: bool = True

    def __post_init__(self):
        owner, topo = "SynthesisSpec", self.topology
        put = partial(object.__setattr__, self)
        scen = tuple(self.scenarios)
        if not scen or not all(isinstance(s, ObjectScenario) for s in scen):
            raise ModelError(f"{owner}: scenarios must be ObjectScenario values, got {scen!r}")
        put("scenarios", scen)
        nd = topo.n_dims
        lo = topo.dimension_lower if self.dims_lower is None else self.dims_lower
        hi = topo.dimension_upper if self.dims_upper is None else self.dims_upper
        lo, hi = (
            vector(owner, "dims_lower", lo, nd, "m"),
            vector(owner, "dims_upper", hi, nd, "m"),
        )
        if np.any(lo > hi):
            raise ModelError(f"{owner}: dims_lower must be <= dims_upper, got {lo} and {hi}")
        put("dims_lower", tuple(lo.tolist()))
        put("dims_upper", tuple(hi.tolist()))
        cells = (1,) * nd if self.cells is None else tuple(int(c) for c in self.cells)
        if len(cells) != nd or min(cells, default=1) < 1:
            raise ModelError(f"{owner}: cells must be {nd} integers >= 1, got {self.cells!r}")
        if any(c > 1 and a == b for c, a, b in zip(cells, lo, hi, strict=True)):
            raise ModelError(f"{owner}: a fixed dimension has 1 cell, got cells={cells}")
        put("cells", cells)
        put("gain_lower", tuple(np.asarray(self.gain_lower, dtype=float).ravel().tolist()))
        put("gain_upper", tuple(np.asarray(self.gain_upper, dtype=float).ravel().tolist()))
        if self.k is not None and self.k != topo.n_pads:
            raise ModelError(
                f"{owner}: k must equal the topology's {topo.n_pads} pads, got {self.k}"
            )
        unknown = [n for n in self.placement if n not in topo.dimension_names]
        if unknown:
            raise ModelError(f"{owner}: placement names no dimension of {topo.name!r}: {unknown}")
        object.__setattr__(self, "placement", tuple(str(n) for n in self.placement))
        for name, low in (("samples", 3), ("chunk_size", 1), ("refine_per_object", 1)):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise ModelError(f"{owner}: {name} must be an integer >= {low}, got {value!r}")
        if not self.reach_tol > 0:
            raise ModelError(f"{owner}: reach_tol must be > 0 [m], got {self.reach_tol}")
        if not isinstance(self.options, NLPOptions):
            raise ModelError(f"{owner}: options must be NLPOptions, got {self.options!r}")
        if not isinstance(self.policy, SolvePolicy):
            raise ModelError(f"{owner}: policy must be a SolvePolicy, got {self.policy!r}")

    @property
    def n_cells(self) -> int:
        """Number of cells of the dimension grid."""
        return int(np.prod(self.cells))

    @property
    def shared_dims(self) -> np.ndarray:
        """Indices of the dimensions one gripper shares across objects (not placement)."""
        names = self.topology.dimension_names
        return np.array([i for i, n in enumerate(names) if n not in self.placement], dtype=int)

    def cell_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Lower and upper bounds of every cell, shape (n_cells, n_dims) [m].

        Cell ``c`` is ``np.unravel_index(c, cells)`` of the per-dimension intervals
        (C order: the last dimension varies fastest).
        """
        lo, hi = np.asarray(self.dims_lower), np.asarray(self.dims_upper)
        edges = [np.linspace(a, b, c + 1) for a, b, c in zip(lo, hi, self.cells, strict=True)]
        lower, upper = [], []
        for idx in np.ndindex(*self.cells):
            lower.append([e[i] for e, i in zip(edges, idx, strict=True)])
            upper.append([e[i + 1] for e, i in zip(edges, idx, strict=True)])
        return frozen(lower), frozen(upper)

    def problem(self, model: GraspModel | None = None) -> GraspProblem:
        """The :class:`~codesign.nlp.GraspProblem` (builds the model unless given)."""
        model = (
            GraspModel(self.topology, self.contact_law, self.controller) if model is None else model
        )
        return GraspProblem(
            model, self.f_min, self.f_max, np.asarray(self.gain_lower), np.asarray(self.gain_upper),
            friction_margin=self.friction_margin,
            torque_limits=None if self.torque_limits is None else np.asarray(self.torque_limits),
            clearance=self.clearance, outline_samples=self.outline_samples,
            link_samples=self.link_samples,
        )  # fmt: skip


# ---------------------------------------------------------------------------
# work units
# ---------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class SynthesisUnit:
    """A chunk of combinations of one object, to be solved in every cell.

    Parameters
    ----------
    scenario : int
        Index of the object in the spec.
    combination_ids : ndarray of int (m,)
        Rows of the object's :class:`CombinationSet`.
    combinations : tuple of Combination
        The NLP inputs (initial penetrations and slopes from the force stage).
    dn_lower, dn_upper : ndarray (m, k)
        Penetration range of the reach search [m] (f_min to f_max).
    cells_lower, cells_upper : ndarray (n_cells, n_dims)
        The dimension cells [m].
    policy : SolvePolicy
        How each (combination, cell) is solved (attempts, limits, screen, stall rule).
    reach_tol : float
        Accepted pad-placement residual [m].
    """

    scenario: int
    combination_ids: np.ndarray
    combinations: tuple
    dn_lower: np.ndarray
    dn_upper: np.ndarray
    cells_lower: np.ndarray
    cells_upper: np.ndarray
    policy: SolvePolicy = field(default_factory=SolvePolicy)
    reach_tol: float = 1e-5


def _column(kind: str, units: str | None = "1", column: str | None = None) -> dict:
    """The metadata of a field of :class:`CellRecord`: ``kind``, ``units``, table ``column``."""
    return {"kind": kind, "units": units, "column": column}


@dataclass(frozen=True, eq=False)
class CellRecord:
    """Outcome of one work unit, a (scenario, combination, cell) of Algorithm 6.1.

    The one record of a work unit: the synthesis returns it, the results file
    stores one column per field (:meth:`codesign.results.ResultsWriter.append_feasibility`,
    which also accepts any object with these attribute names; the fields with
    defaults may be missing there) and reads it back on resume
    (``codesign.results.FeasibilityRow`` is this class), and the matrices of
    :class:`ScenarioStudy` have one array per field too. Each field's
    ``metadata`` holds its ``kind`` (``key`` for the unit's place, ``bool``,
    ``int``, ``float``, ``str``, or ``vector`` for a point's entries), its
    ``units`` (``None``: set by the study, e.g. the objective's or the topology's)
    and, where a table names it otherwise, its ``column`` (``success`` is
    ``feasible``); see :meth:`columns`.

    Parameters
    ----------
    scenario : int or str
        Index of the object in the spec (or, for the results file, its name).
    combination : int
        Row of the scenario's combinations.
    cell : int
        Dimension cell (row of :meth:`SynthesisSpec.cell_bounds`).
    success : bool
        Feasible: IPOPT converged and the numeric re-verification passed.
    status : str
        IPOPT's return status of the last attempt, ``Verification_Failed`` (see
        :class:`codesign.nlp.CodesignResult`) or ``Unreachable`` (no NLP solved).
    message : str
        Why it is not a success.
    iterations, attempts : int
        IPOPT iterations (summed over the attempts) and NLP starts.
    solve_time : float
        Wall time of the attempts [s].
    objective : float
        NLP objective (its units depend on the objective chosen).
    margin : float
        Criterion margin m [-] of the numeric re-verification of the last
        attempt's point, a failed solve's iterate included (a number, not a
        verdict).
    decay_rate : float
        −max Re λ(A) [1/s] at that point.
    certified : bool
        A verdict: true only for a success (a converged solve that passed every
        check) that the criterion certifies; never for a failed solve.
    reach_residual : float
        Pad-placement residual of the reach search [m].
    dims, q_g, gains, dn, slopes, f_n, f_t, tau_star : ndarray or None
        The last attempt's point (NaN when unreachable; None = NaN): dimensions
        [m], joints [rad or m], gains, penetrations [m], slopes [-], forces [N],
        feed-forward torques [N·m or N].
    """

    scenario: int | str = field(metadata=_column("key", None))
    combination: int = field(metadata=_column("key", None))
    cell: int = field(metadata=_column("key", None))
    success: bool = field(metadata=_column("bool", "1", "feasible"))
    status: str = field(metadata=_column("str", ""))
    message: str = field(default="", metadata=_column("str", ""))
    iterations: int = field(default=0, metadata=_column("int", "1"))
    attempts: int = field(default=0, metadata=_column("int", "1"))
    solve_time: float = field(default=math.nan, metadata=_column("float", "s"))
    objective: float = field(default=math.nan, metadata=_column("float", None))
    margin: float = field(default=math.nan, metadata=_column("float", "1"))
    decay_rate: float = field(default=math.nan, metadata=_column("float", "1/s"))
    certified: bool = field(default=False, metadata=_column("bool", "1"))
    reach_residual: float = field(default=math.nan, metadata=_column("float", "m"))
    dims: np.ndarray | None = field(default=None, metadata=_column("vector", None))
    q_g: np.ndarray | None = field(default=None, metadata=_column("vector", None))
    gains: np.ndarray | None = field(default=None, metadata=_column("vector", None))
    dn: np.ndarray | None = field(default=None, metadata=_column("vector", None))
    slopes: np.ndarray | None = field(default=None, metadata=_column("vector", None))
    f_n: np.ndarray | None = field(default=None, metadata=_column("vector", None))
    f_t: np.ndarray | None = field(default=None, metadata=_column("vector", None))
    tau_star: np.ndarray | None = field(default=None, metadata=_column("vector", None))

    @classmethod
    def columns(cls, kinds: tuple[str, ...] = ("bool", "int", "float", "str", "vector")) -> tuple:
        """``(column, field, kind, units)`` of each field of a kind in ``kinds``, in order.

        The tables of the record (the ``/feasibility`` datasets, the
        :class:`ScenarioStudy` matrices) name each field ``column``: the field's
        name unless its metadata says otherwise.
        """
        return tuple(
            (f.metadata["column"] or f.name, f.name, f.metadata["kind"], f.metadata["units"])
            for f in dataclasses.fields(cls)
            if f.metadata["kind"] in kinds
        )

    @classmethod
    def solved(cls, head: dict, result, *, iterations: int, attempts: int, solve_time: float,
               reach_residual: float) -> CellRecord:  # fmt: skip
        """The record of a (combination, cell) the NLP solved: ``result``'s solution record.

        ``head`` holds ``scenario``, ``combination`` and ``cell``; ``result`` is the
        last attempt's :class:`~codesign.nlp.CodesignResult`; ``iterations`` and
        ``solve_time`` [s] are summed over the ``attempts``.
        """
        v = result.verification
        return cls(
            **head, success=result.success, status=result.status, message=result.message,
            iterations=iterations, attempts=attempts, solve_time=solve_time,
            objective=result.objective, margin=v.margin, decay_rate=v.decay_rate,
            certified=bool(result.success and v.certified),  # a verdict: only of a solution
            reach_residual=reach_residual, dims=v.dims, q_g=v.q_g,
            gains=v.gains, dn=v.dn, slopes=v.slopes, f_n=v.f_n, f_t=v.f_t, tau_star=v.tau_star,
        )  # fmt: skip

    @classmethod
    def unsolved(cls, model, head: dict, *, status: str, message: str,
                 reach_residual: float) -> CellRecord:  # fmt: skip
        """The record of a (combination, cell) that never reached the NLP (NaN arrays)."""
        nan = lambda n: np.full(n, np.nan)  # noqa: E731
        k, ng = model.k, model.n_g
        return cls(
            **head, success=False, status=status, message=message, iterations=0, attempts=0,
            solve_time=0.0, objective=math.nan, margin=math.nan, decay_rate=math.nan,
            certified=False, reach_residual=reach_residual, dims=nan(model.topology.n_dims),
            q_g=nan(ng), gains=nan(model.controller.n_gains), dn=nan(k), slopes=nan(k),
            f_n=nan(k), f_t=nan(k), tau_star=nan(ng),
        )  # fmt: skip
