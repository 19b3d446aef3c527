"""The results reader's views: typed, frozen dataclasses of a results file's groups.

Private module of :mod:`codesign.results` (re-exported there; see there and
``results/README.md`` for the layout). :class:`codesign.results.ResultsFile` fills
them; :func:`map_dataset` opens a map with xarray.

Import convention::

    import codesign as cds

    with cds.results.open("results/study.h5") as res:
        best: cds.results.DesignView = res.designs["best"]
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, make_dataclass
from pathlib import Path
from typing import Any

import numpy as np

from codesign._util import reads_through
from codesign.results._units import SCALARS, VECTORS
from codesign.stability import StabilityRecord

__all__ = [
    "CombinationsView",
    "ContactsView",
    "DesignView",
    "FeasibilityTable",
    "FeasibilityView",
    "MapView",
    "ObjectView",
    "PlanView",
    "RefinementView",
    "RegionView",
    "SimulationView",
    "map_dataset",
]


@dataclass(frozen=True, eq=False)
class ObjectView:
    """``/object/<name>``: boundary samples (body frame) and mass properties.

    ``s`` [-], ``points`` [m], ``normals`` [-], ``curvature`` [1/m], ``rho`` [m]
    (inf: flat), ``centres`` [m], ``kind`` (str), ``mass`` [kg], ``inertia``
    [kg·m²], ``pose`` [m, m, rad], ``centroid`` [m], ``wrench`` [N, N, N·m],
    ``gravity`` [m/s²].
    """

    name: str
    index: int
    description: str
    s: np.ndarray
    points: np.ndarray
    normals: np.ndarray
    curvature: np.ndarray
    rho: np.ndarray
    centres: np.ndarray
    kind: np.ndarray
    mass: float
    inertia: float
    pose: np.ndarray
    centroid: np.ndarray
    wrench: np.ndarray
    gravity: np.ndarray


@dataclass(frozen=True, eq=False)
class CombinationsView:
    """``/combinations/<name>``: combinations and their force stage (body frame).

    ``indices`` (m, k); ``preselected``, ``force_feasible`` (m,) bool;
    ``preselect_reason``, ``force_status``, ``force_reason`` (m,) str;
    ``objective`` (m,) [N²]; ``f_n``, ``f_t`` (m, k) [N]; ``forces`` (m, k, 2) [N];
    ``dn`` (m, k) [m]; ``c`` (m, k) [-]; ``pad_centres`` (m, k, 2) [m];
    ``approach`` (m, k, 2) unit vectors.
    """

    scenario: str
    mu_eff: float
    indices: np.ndarray
    preselected: np.ndarray
    preselect_reason: np.ndarray
    force_feasible: np.ndarray
    force_status: np.ndarray
    force_reason: np.ndarray
    objective: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    forces: np.ndarray
    dn: np.ndarray
    c: np.ndarray
    pad_centres: np.ndarray
    approach: np.ndarray


def _complete(self) -> bool:
    """Every work unit is stored."""
    return bool(np.all(self.done))


FeasibilityTable = make_dataclass(
    "FeasibilityTable",
    [
        ("scenario", str),
        ("done", np.ndarray),
        *((ds, np.ndarray) for ds, _, _, _ in SCALARS),
        *((ds, np.ndarray) for ds in VECTORS),
    ],
    namespace={
        "complete": property(_complete),
        "__module__": __name__,
        "__doc__": """\
``/feasibility/<name>``: one entry per work unit (combination, cell).

``done`` says which units are stored; the others hold NaN / False / "" / 0.
Then one array per field of the row record
(:class:`codesign.synthesis.CellRecord`), named as in the file (``success`` is
``feasible``): scalars (m, n_cells) ``feasible``, ``certified`` (bool),
``margin`` [-], ``decay_rate`` [1/s], ``status``, ``message`` (str),
``iterations``, ``attempts`` (int), ``solve_time`` [s], ``objective``,
``reach_residual`` [m]; points (m, n_cells, ·) ``dims``, ``q_g``, ``gains``,
``dn``, ``slopes``, ``f_n``, ``f_t``, ``tau_star``. ``complete``: every unit is
stored.
""",
    },
    frozen=True,
    eq=False,
)


@dataclass(frozen=True, eq=False)
class FeasibilityView:
    """``/feasibility``: the dimension cells and one table per object.

    ``cell_lower``, ``cell_upper`` (n_cells, n_dims) [dimension units]; ``edges``
    the per-dimension interval edges; ``tables`` by object name (also ``view[name]``).
    """

    dimension_names: tuple[str, ...]
    dimension_units: tuple[str, ...]
    cells: np.ndarray
    cell_lower: np.ndarray
    cell_upper: np.ndarray
    edges: Mapping[str, np.ndarray]
    tables: Mapping[str, FeasibilityTable]

    def __getitem__(self, scenario: str) -> FeasibilityTable:
        return self.tables[scenario]

    @property
    def n_cells(self) -> int:
        """Number of dimension cells."""
        return int(self.cell_lower.shape[0])


@dataclass(frozen=True, eq=False)
class ContactsView:
    """``/designs/<id>/contacts``: per contact (k rows), enough to rebuild the object's Kp.

    ``point`` [m] and outward ``normal`` in the object's body frame (the object end
    of the overlap and the outward normal there); ``sample_point``,
    ``sample_normal`` the boundary sample of the combination; ``curvature`` [1/m],
    ``radius_of_curvature`` [m] (inf: flat); ``pad_radius``, ``effective_radius``
    [m]; ``pad_centre`` [m] (world); ``dn``, ``dt`` [m]; ``c`` [-]; ``f_n``,
    ``f_t`` [N]; ``force`` [N], ``contact_normal`` (pad → object), ``tangent``
    (world); ``stiffness`` (k, 2, 2) [N/m], rows (f_t, f_n), columns (δt, δn);
    ``law`` the contact law's parameters (SI).
    """

    pad_names: tuple[str, ...]
    law: Mapping[str, Any]
    point: np.ndarray
    normal: np.ndarray
    sample_point: np.ndarray
    sample_normal: np.ndarray
    curvature: np.ndarray
    radius_of_curvature: np.ndarray
    pad_radius: np.ndarray
    effective_radius: np.ndarray
    pad_centre: np.ndarray
    dn: np.ndarray
    dt: np.ndarray
    c: np.ndarray
    f_n: np.ndarray
    f_t: np.ndarray
    force: np.ndarray
    contact_normal: np.ndarray
    tangent: np.ndarray
    stiffness: np.ndarray


@dataclass(frozen=True, eq=False)
class SimulationView:
    """``/designs/<id>/simulation``: the nonlinear check.

    ``verdict`` (str, one of :data:`codesign.stability.VERDICTS`), fitted ``rate``
    and linear ``predicted_rate`` [1/s], ``success``, ``message``, ``wall_time``
    [s], ``perturbation`` (n,), and the trajectory ``t`` [s], ``q``, ``qd``
    (samples, n), ``dn`` [m], ``slipping`` (samples, k); ``horizon_needed`` [s]
    (the horizon the verdict needs, NaN in files written before it was stored)
    and ``reason`` (why ``inconclusive``, else empty).
    """

    verdict: str
    rate: float
    predicted_rate: float
    success: bool
    message: str
    wall_time: float
    perturbation: np.ndarray
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    dn: np.ndarray
    slipping: np.ndarray
    horizon_needed: float = math.nan
    reason: str = ""


@reads_through("stability", StabilityRecord)
@dataclass(frozen=True, eq=False)
class DesignView:
    """``/designs/<id>``: one design, its linearisation and its checks.

    ``dims`` [dimension units] with ``dimension_names``; ``gains`` with
    ``gain_names``; configuration ``q`` with ``coordinate_names``; ``tau_star``;
    ``D``, ``Kp``, ``Kd`` (n, n) in SI (see ``results/README.md``);
    ``eigenvalues`` of A [1/s] (complex); ``stability`` the stored
    :class:`~codesign.stability.StabilityRecord`, whose ``alpha`` [1/s²],
    ``beta`` [1/s], ``gamma`` [1/s²], ``delta`` [1/s], ``margin`` [-],
    ``certified`` (a verdict: only of a success) and ``decay_rate`` [1/s] read
    through as attributes; ``contacts``; ``simulation`` (None if not run).

    Classical quality of the contacts (layout 1.1; ``None``/NaN in 1.0 files):
    ``force_closure``, the Ferrari–Canny ``epsilon`` [-] (the largest ball about
    the origin in the hull of the friction-cone edge wrenches with unit normal
    forces, torques divided by ``epsilon_torque_scale`` [m]; 0 without closure).
    """

    id: str
    success: bool
    status: str
    message: str
    scenario: str
    combination: int
    cell: int
    topology: str
    controller: str
    dimension_names: tuple[str, ...]
    dims: np.ndarray
    gain_names: tuple[str, ...]
    gains: np.ndarray
    coordinate_names: tuple[str, ...]
    q: np.ndarray
    tau_star: np.ndarray
    D: np.ndarray
    Kp: np.ndarray
    Kd: np.ndarray
    eigenvalues: np.ndarray
    equilibrium_residual: np.ndarray
    stability: StabilityRecord
    residual: float
    iterations: int
    solve_time: float
    objective: float
    contacts: ContactsView
    simulation: SimulationView | None
    force_closure: bool | None = None
    epsilon: float = math.nan
    epsilon_torque_scale: float = math.nan


@reads_through("stability", StabilityRecord)
@dataclass(frozen=True, eq=False)
class MapView:
    """``/maps/<name>``: a stability map on a grid of gains.

    ``axes`` (gain names), ``values`` (1-D axis values by axis), ``units`` (by
    axis and by value), and on the grid (axis 0 = ``axes[0]``) ``stability``, a
    :class:`~codesign.stability.StabilityRecord` of arrays whose ``margin`` [-],
    ``certified`` (bool), ``decay_rate`` [1/s], ``alpha`` [1/s²], ``beta``
    [1/s], ``gamma`` [1/s²], ``delta`` [1/s] read through as attributes;
    ``attrs`` holds the rest (design gains, robustness distances).
    """

    name: str
    path: Path
    design: str
    axes: tuple[str, ...]
    values: Mapping[str, np.ndarray]
    units: Mapping[str, str]
    stability: StabilityRecord
    attrs: Mapping[str, Any]

    def to_xarray(self):
        """The map as an ``xarray.Dataset`` with the gains as named coordinates (loaded)."""
        return map_dataset(self.path, self.name)


def map_dataset(path, name: str):
    """Open ``/maps/<name>`` of a results file with xarray (engine h5netcdf), loaded in memory.

    The axes come out as dimension coordinates named after the gains, each value
    as a data variable on them, with their ``units`` attributes.

    Returns
    -------
    xarray.Dataset
    """
    import xarray as xr

    with xr.open_dataset(path, group=f"maps/{name}", engine="h5netcdf", phony_dims="access") as ds:
        return ds.load()


@dataclass(frozen=True, eq=False)
class PlanView:
    """``/plan/<object>``: Algorithm 6.2 for one object of a given gripper.

    ``indices`` (m, k) boundary samples of each combination, ``status`` and
    ``message`` per combination, ``force_bound`` and ``total_force`` [N²],
    ``best_s`` the best grasp's boundary fractions [-]; ``attrs``: ``success``,
    ``reason``, ``mode``, ``n_solves``, ``best`` (row, -1 if none), ``design``
    (the id the best grasp is stored as under ``/designs``).
    """

    name: str
    indices: np.ndarray
    status: np.ndarray
    message: np.ndarray
    force_bound: np.ndarray
    total_force: np.ndarray
    best_s: np.ndarray
    attrs: Mapping[str, Any]


@dataclass(frozen=True, eq=False)
class RefinementView:
    """``/refinement``: per scenario of the refined design, served or not.

    ``object`` (names), ``combination``, ``success``, ``message`` (why not),
    ``margin`` [-], ``decay_rate`` [1/s], ``design`` (the id it was stored as,
    ``""`` when not served); ``attrs``: ``method``, ``status``, ``message``,
    ``success``, ``cell``, ``worst_margin``, ``iterations``, ``objective`` (what the
    design optimises) and ``active_terms`` (what decides it at the optimum, separated by
    ``"; "``; both empty in files written before they were recorded).
    """

    object: np.ndarray
    combination: np.ndarray
    success: np.ndarray
    message: np.ndarray
    margin: np.ndarray
    decay_rate: np.ndarray
    design: np.ndarray
    attrs: Mapping[str, Any]


@dataclass(frozen=True, eq=False)
class RegionView:
    """``/regions/<name>``: a grasp-region map over the two contact positions (Bloss, 1993).

    ``s1``, ``s2`` are the boundary fractions of pad 1 and pad 2 [-] (the axes);
    on the grid (axis 0 = ``s1``): ``feasible`` (bool), ``margin`` [-],
    ``decay_rate`` [1/s], ``status``; ``attrs`` holds the rest (object, arcs,
    region sizes).
    """

    name: str
    s1: np.ndarray
    s2: np.ndarray
    feasible: np.ndarray
    margin: np.ndarray
    decay_rate: np.ndarray
    status: np.ndarray
    attrs: Mapping[str, Any]
