"""The declarations of a run: its objects, their combinations, the feasibility tables.

Private module of :mod:`codesign.results`: the part of
:class:`~codesign.results.ResultsWriter` that a run calls before it solves
(``/object``, ``/combinations``, ``/feasibility``). On resume, declaring again
checks the declarations against the stored ones and writes nothing.

Import convention::

    from codesign.results import ResultsWriter
"""

from __future__ import annotations

import itertools
import math

import h5py
import numpy as np

from codesign.errors import ResultsError
from codesign.results import _layout as L
from codesign.results._units import RESERVED_NAMES, SCALARS

__all__ = ["Declarations"]

XY = ("x", "y")
"""Values of the ``xy`` scale: the components of planar vectors."""
_count = itertools.count()


def _scratch() -> h5py.File:
    """An empty HDF5 file in memory (to compare a re-declaration with the stored one)."""
    return h5py.File(f"codesign-scratch-{next(_count)}.h5", "w", driver="core",
                     backing_store=False)  # fmt: skip


class Declarations:
    """:class:`~codesign.results.ResultsWriter`'s declaring methods (a mixin).

    Uses the writer's ``path``, ``resumed``, ``_scenarios``, ``_dirty``,
    ``_writable()``, ``_scenario()`` and ``_commit()``.
    """

    def _declare(self, parent: str, name: str, fill, *, subset: bool = False) -> bool:
        """Create ``/parent/name`` with ``fill(group)``, or on resume check it is unchanged.

        Returns True if it was written now.
        """
        f = self._writable()
        if name not in f[parent]:
            fill(f[parent].create_group(name))
            self._dirty = True
            return True
        if not self.resumed:
            raise ResultsError(f"ResultsWriter: /{parent}/{name} is already written")
        with _scratch() as scratch:
            fill(scratch.create_group(name))
            if not L.groups_equal(scratch[name], f[parent][name], subset=subset):
                raise ResultsError(
                    f"ResultsWriter.resume: /{parent}/{name} in {self.path} differs from the "
                    "one declared now; the study or the code changed since the interrupted run"
                )
        return False

    # ---- objects and combinations -----------------------------------------

    def write_object(
        self, name: str, boundary, *, mass: float, inertia: float, pose, centroid=(0.0, 0.0),
        wrench=(0.0, 0.0, 0.0), gravity=(0.0, 0.0), description: str = "",
    ) -> int:  # fmt: skip
        """Declare an object (scenario) and store its boundary samples: ``/object/<name>``.

        Parameters
        ----------
        name : str
            Object name (unique; not one of :data:`RESERVED_NAMES`).
        boundary : codesign.objects.Boundary
            Samples in the body frame (origin at the centre of mass).
        mass : float
            Mass [kg].
        inertia : float
            Inertia about the centre of mass [kg·m²].
        pose : array_like (3,)
            Pose ``(dx, dy, θ)`` of the body frame in the world [m, m, rad].
        centroid : array_like (2,)
            Centre of mass in the shape's own frame [m].
        wrench : array_like (3,)
            External force [N] and moment [N·m], world frame.
        gravity : array_like (2,)
            Gravitational acceleration [m/s²], world frame.
        description : str
            The shape, e.g. ``boundary.shape_name``.

        Returns
        -------
        int
            The scenario index (rows of :meth:`append_feasibility` may use it).
        """
        name = L.check_name("write_object", "name", name)
        if name in RESERVED_NAMES:
            raise ResultsError(
                f"write_object: name {name!r} is reserved ({sorted(RESERVED_NAMES)})"
            )
        index = self._scenarios.index(name) if name in self._scenarios else len(self._scenarios)
        values = {}
        given = {"pose": pose, "centroid": centroid, "wrench": wrench, "gravity": gravity}
        for key, unit, dim in (("pose", ("m", "m", "rad"), "pose_component"),
                               ("centroid", ("m", "m"), "xy"),
                               ("wrench", ("N", "N", "N*m"), "wrench_component"),
                               ("gravity", ("m/s^2", "m/s^2"), "xy")):  # fmt: skip
            v = np.asarray(given[key], dtype=float).reshape(-1)
            if v.shape != (len(unit),) or not np.all(np.isfinite(v)):
                raise ResultsError(
                    f"write_object: {key} must be {len(unit)} finite numbers "
                    f"[{', '.join(unit)}], got {v}"
                )
            values[key] = (v, unit, dim)
        for key, value, unit in (("mass", mass, "kg"), ("inertia", inertia, "kg*m^2")):
            if not (math.isfinite(float(value)) and float(value) > 0):
                raise ResultsError(
                    f"write_object: {key} must be finite and > 0 [{unit}], got {value}"
                )

        def fill(g: h5py.Group) -> None:
            g.attrs["index"] = index
            g.attrs["description"] = str(description or getattr(boundary, "shape_name", ""))
            g.attrs["frame"] = "body"
            L.scale(g, "sample", np.arange(np.asarray(boundary.s).shape[0]), "1")
            L.scale(g, "xy", XY, "")
            L.scale(g, "pose_component", ("dx", "dy", "theta"), "")
            L.scale(g, "wrench_component", ("f_x", "f_y", "m_z"), "")
            per, vec = ("sample",), ("sample", "xy")
            L.put(g, "s", boundary.s, "1", dims=per)
            L.put(g, "points", boundary.points, "m", dims=vec)
            L.put(g, "normals", boundary.normals, "1", dims=vec)
            L.put(g, "curvature", boundary.curvature, "1/m", dims=per)
            L.put(g, "rho", boundary.rho, "m", dims=per)
            L.put(g, "centres", boundary.centres, "m", dims=vec)
            L.put(g, "kind", np.asarray(boundary.kind, dtype=str), "", dims=per)
            L.put(g, "mass", float(mass), "kg")
            L.put(g, "inertia", float(inertia), "kg*m^2")
            for key, (v, unit, dim) in values.items():
                L.put(g, key, v, unit, dims=(dim,))

        self._declare("object", name, fill)
        if name not in self._scenarios:
            self._scenarios.append(name)
        return index

    def write_combinations(self, scenario, combinations, force_stage) -> None:
        """Store the enumerated combinations and their force stage: ``/combinations/<name>``.

        Parameters
        ----------
        scenario : int or str
            A declared object.
        combinations : codesign.planning.CombinationSet or alike
            ``indices`` (m, k) sample indices (column i → pad i), ``kept`` (m,)
            passed the pre-selection, ``reasons`` (m,) why not.
        force_stage : codesign.planning.ForceStage or alike
            ``feasible, status, reason, objective`` (m,), ``f_n, f_t, dn, slopes``
            (m, k), ``forces, pad_centres, approach`` (m, k, 2), body frame.
        """
        name = self._scenario(scenario)
        idx = np.asarray(combinations.indices, dtype=np.int64)
        if idx.ndim != 2:
            raise ResultsError(f"write_combinations: indices must be (m, k), got {idx.shape}")
        m, k = idx.shape
        shapes = {
            "kept": (m,), "reasons": (m,), "feasible": (m,), "status": (m,), "reason": (m,),
            "objective": (m,), "f_n": (m, k), "f_t": (m, k), "dn": (m, k), "slopes": (m, k),
            "forces": (m, k, 2), "pad_centres": (m, k, 2), "approach": (m, k, 2),
        }  # fmt: skip
        data = {}
        for key, shape in shapes.items():
            source = combinations if key in ("kept", "reasons") else force_stage
            value = np.asarray(getattr(source, key))
            if value.shape != shape:
                raise ResultsError(
                    f"write_combinations: {key} must have shape {shape}, got {value.shape}"
                )
            data[key] = value

        def fill(g: h5py.Group) -> None:
            g.attrs["mu_eff"] = float(getattr(force_stage, "mu_eff", math.nan))
            g.attrs["frame"] = "body"
            L.scale(g, "combination", np.arange(m), "1")
            L.scale(g, "contact", np.arange(k), "1")
            L.scale(g, "xy", XY, "")
            row, per, vec = ("combination",), ("combination", "contact"), (
                "combination", "contact", "xy")  # fmt: skip
            L.put(g, "indices", idx, "1", dims=per)
            L.put(g, "preselected", data["kept"].astype(bool), "1", dims=row)
            L.put(g, "preselect_reason", data["reasons"].astype(str), "", dims=row)
            L.put(g, "force_feasible", data["feasible"].astype(bool), "1", dims=row)
            L.put(g, "force_status", data["status"].astype(str), "", dims=row)
            L.put(g, "force_reason", data["reason"].astype(str), "", dims=row)
            L.put(g, "objective", data["objective"], "N^2", dims=row)
            L.put(g, "f_n", data["f_n"], "N", dims=per)
            L.put(g, "f_t", data["f_t"], "N", dims=per)
            L.put(g, "forces", data["forces"], "N", dims=vec)
            L.put(g, "dn", data["dn"], "m", dims=per)
            L.put(g, "c", data["slopes"], "1", dims=per)
            L.put(g, "pad_centres", data["pad_centres"], "m", dims=vec)
            L.put(g, "approach", data["approach"], "1", dims=vec)

        self._declare("combinations", name, fill)

    # ---- feasibility -------------------------------------------------------

    def start_feasibility(
        self, model, cell_lower, cell_upper, cells, *, objective_units: str = "1"
    ) -> None:
        """Create the combination × cell tables of every declared object: ``/feasibility``.

        Each table is preallocated with one entry per work unit (combination,
        cell) and a ``done`` mask, so the rows are in canonical order whatever
        order the units arrive in. Declare every object (:meth:`write_object`,
        :meth:`write_combinations`) before calling it.

        Parameters
        ----------
        model : codesign.model.GraspModel
            Names and units of dimensions, joints and gains, and k.
        cell_lower, cell_upper : array_like (n_cells, n_dims)
            Dimension bounds of every cell [dimension units].
        cells : sequence of int (n_dims,)
            Cells per dimension; the cells must be the Cartesian product of the
            per-dimension intervals in C order (the last dimension fastest).
        objective_units : str
            Units of the NLP objective: ``"1"`` (the NLP's objectives are scaled to
            be dimensionless) except ``"m^2"`` for ``min_size`` (Σ dims²).
        """
        from codesign.maps import gain_units

        topo = model.topology
        nd, n_g, k = topo.n_dims, model.n_g, model.k
        lower = np.asarray(cell_lower, dtype=float)
        upper = np.asarray(cell_upper, dtype=float)
        counts = np.asarray(cells, dtype=np.int64).reshape(-1)
        n_cells = int(np.prod(counts)) if counts.size else 1
        if lower.shape != (n_cells, nd) or upper.shape != (n_cells, nd):
            raise ResultsError(
                f"start_feasibility: cell_lower and cell_upper must be ({n_cells}, {nd}) for "
                f"cells={counts.tolist()}, got {lower.shape} and {upper.shape}"
            )
        if counts.shape != (nd,) or np.any(counts < 1):
            raise ResultsError(
                f"start_feasibility: cells must be {nd} integers >= 1, got {cells!r}"
            )
        edges = []
        for d in range(nd):
            e = np.concatenate([np.unique(lower[:, d]), np.unique(upper[:, d])[-1:]])
            if e.size != counts[d] + 1:
                raise ResultsError(
                    f"start_feasibility: dimension {topo.dimension_names[d]!r} has "
                    f"{e.size - 1} distinct intervals, cells says {counts[d]}"
                )
            edges.append(e)
        grid = np.array(list(itertools.product(*(range(c) for c in counts)))).reshape(-1, nd)
        expect_lo = np.array([[edges[d][i] for d, i in enumerate(row)] for row in grid])
        expect_hi = np.array([[edges[d][i + 1] for d, i in enumerate(row)] for row in grid])
        if not (np.array_equal(expect_lo, lower) and np.array_equal(expect_hi, upper)):
            raise ResultsError(
                "start_feasibility: the cells are not the Cartesian product of the per-"
                "dimension intervals in C order (last dimension fastest)"
            )
        dim_units = tuple(d.unit for d in topo.dimensions)
        joint_units = L.coordinate_units(topo)[3:]
        torque_units = L.force_units(topo)[3:]
        names = topo.dimension_names
        per_cell = ("cell", "dimension")

        def header(g: h5py.Group) -> None:
            L.scale(g, "dimension", np.array(names, dtype=str), "")
            L.scale(g, "cell", np.arange(n_cells), "1")
            L.put(g, "dimension_names", np.array(names, dtype=str), "", dims=("dimension",))
            L.put(g, "dimension_units", np.array(dim_units, dtype=str), "", dims=("dimension",))
            L.put(g, "cells", counts, "1", dims=("dimension",))
            L.put(g, "cell_lower", lower, dim_units, dims=per_cell, components=names)
            L.put(g, "cell_upper", upper, dim_units, dims=per_cell, components=names)
            eg = g.create_group("edges")
            for d, e in enumerate(edges):
                L.scale(eg, names[d], e, dim_units[d])

        f = self._writable()
        if "cell_lower" not in f["feasibility"]:
            header(f["feasibility"])
        elif not self.resumed:
            raise ResultsError("ResultsWriter: /feasibility is already started")
        else:
            with _scratch() as scratch:
                header(scratch)
                if not L.groups_equal(scratch["/"], f["feasibility"], subset=True):
                    raise ResultsError(
                        f"ResultsWriter.resume: /feasibility in {self.path} has other cells "
                        "than declared now; the study changed since the interrupted run"
                    )
        # per-entry vectors: (entries, units, names, dimension scale)
        vectors = {
            "dims": (nd, dim_units, names, "dimension"),
            "q_g": (n_g, joint_units, topo.joint_names, "joint"),
            "gains": (model.controller.n_gains, gain_units(model), model.controller.gain_names,
                      "gain"),
            "dn": (k, "m", topo.pad_names, "contact"),
            "slopes": (k, "1", topo.pad_names, "contact"),
            "f_n": (k, "N", topo.pad_names, "contact"),
            "f_t": (k, "N", topo.pad_names, "contact"),
            "tau_star": (n_g, torque_units, topo.joint_names, "joint"),
        }  # fmt: skip
        if not isinstance(objective_units, str):
            raise ResultsError(
                f"start_feasibility: objective_units must be a str, got {objective_units!r}"
            )
        for name in self._scenarios:
            if name not in f["combinations"]:
                raise ResultsError(f"start_feasibility: write_combinations({name!r}, ...) first")
            m = f["combinations"][name]["indices"].shape[0]

            def tables(g: h5py.Group, m=m) -> None:
                g.attrs["n_units"] = m * n_cells
                L.scale(g, "combination", np.arange(m), "1")
                L.scale(g, "cell", np.arange(n_cells), "1")
                L.scale(g, "dimension", np.array(names, dtype=str), "")
                L.scale(g, "joint", np.array(topo.joint_names, dtype=str), "")
                L.scale(g, "gain", np.array(model.controller.gain_names, dtype=str), "")
                L.scale(g, "contact", np.arange(k), "1")
                unit_dims = ("combination", "cell")
                L.create_table(g, "done", (m, n_cells), "bool", "1", unit_dims)
                for ds, _, kind, unit in SCALARS:
                    unit = objective_units if unit is None else unit
                    L.create_table(g, ds, (m, n_cells), kind, unit, unit_dims)
                for ds, (n, unit, labels, dim) in vectors.items():
                    L.create_table(g, ds, (m, n_cells, n), "float", unit, (*unit_dims, dim))
                    g[ds].attrs["components"] = list(labels)

            if name not in f["feasibility"]:
                tables(f["feasibility"].create_group(name))
            else:
                g = f["feasibility"][name]
                if g["done"].shape != (m, n_cells) or g["dims"].shape != (m, n_cells, nd):
                    raise ResultsError(
                        f"ResultsWriter.resume: /feasibility/{name} has shape {g['done'].shape},"
                        f" expected {(m, n_cells)}"
                    )
        self._commit()  # the tables exist on disk before the first unit is journalled
