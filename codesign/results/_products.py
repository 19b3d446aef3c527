"""The products of a run: designs, maps, plans, the refinement, timings.

Private module of :mod:`codesign.results`: the part of
:class:`~codesign.results.ResultsWriter` that stores what a run computes after
its work units (``/designs``, ``/maps``, ``/regions``, ``/plan``,
``/refinement``, ``/timings``). Each is written into the in-memory file and
committed with the writer's next commit; a resumed run writes them again.

Import convention::

    from codesign.results import ResultsWriter
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import h5py
import numpy as np

from codesign.errors import ResultsError
from codesign.results import _layout as L
from codesign.results._design import check_dataset, fill_dataset, fill_design
from codesign.results._units import single_line

__all__ = ["Products"]


class Products:
    """:class:`~codesign.results.ResultsWriter`'s methods storing a run's products (a mixin).

    Uses the writer's ``resumed``, ``_file``, ``_writable()``, ``_scenario()``
    and ``_changed()``.
    """

    def _replace(self, parent: str, name: str) -> h5py.Group:
        f = self._writable()
        if name in f[parent]:
            if not self.resumed:
                raise ResultsError(f"ResultsWriter: /{parent}/{name} is already written")
            del f[parent][name]
        return f[parent].create_group(name)

    def write_design(
        self, design_id, result, model, simulation=None, *, scenario=None,
        combination: int = -1, cell: int = -1, objective_units: str = "1", record=None,
    ) -> None:  # fmt: skip
        """Store a design and everything needed to check it: ``/designs/<id>``.

        The linearisation, eigenvalues, contact state and grasp quality come from
        ``record`` (:func:`codesign.synthesis.design_record` of ``result`` and
        ``model``, computed here when not given); the per-contact data (object-frame point
        and normal, curvature, pad radius, δn, δt, c, forces, stiffness, and the
        contact law's parameters) suffice to rebuild the object block of Kp
        without codesign (see ``results/README.md``).

        Parameters
        ----------
        design_id : str or int
            Group name.
        result : codesign.nlp.CodesignResult
            The design; ``result.point`` must be set.
        model : codesign.model.GraspModel
            The model the design was solved with.
        simulation : codesign.stability.SimulationResult, optional
            The nonlinear check.
        scenario : int or str, optional
            The object the design grasps.
        combination, cell : int
            Its combination and cell (-1: none).
        objective_units : str
            Units of ``result.objective`` (see :meth:`start_feasibility`).
        record : codesign.synthesis.DesignRecord, optional
            The model's account of the design; None: ``design_record(result, model)``.

        Notes
        -----
        The design also stores the classical grasp quality of its contacts
        (``force_closure`` and the Ferrari–Canny ``epsilon``, computed by
        :func:`codesign.forces.grasp_quality` from the stored body-frame contact
        points, outward normals and the contact law's μ).
        """
        name = L.check_name("write_design", "design_id", design_id)
        if result.point is None:
            raise ResultsError(f"write_design: result.point of design {name!r} is None")
        if record is None:  # computed before anything is replaced
            from codesign.synthesis import design_record

            record = design_record(result, model)
        scen = "" if scenario is None else self._scenario(scenario)
        g = self._replace("designs", name)
        try:
            fill_design(g, record, result, model, simulation, scen, int(combination), int(cell),
                        objective_units=str(objective_units))  # fmt: skip
        except BaseException:  # never leave a half-written design behind
            del self._file["designs"][name]
            raise
        self._changed()

    def write_map(self, name, gain_map, *, design=None) -> None:
        """Store a stability map on its grid: ``/maps/<name>``.

        The axes are 1-D datasets named after the gains and made HDF5 dimension
        scales; every value on the grid has them attached, so xarray (engine
        h5netcdf), h5web and HDFView show named axes. The group is a NeXus
        ``NXdata`` with ``signal = "margin"``, so h5web and silx plot it.

        Parameters
        ----------
        name : str
            Group name.
        gain_map : codesign.maps.GainMap
            Anything with ``to_dataset() -> xarray.Dataset``.
        design : str, optional
            The design the map goes through.
        """
        name = L.check_name("write_map", "name", name)
        design = "" if design is None else L.check_name("write_map", "design", design)
        dataset = gain_map.to_dataset()
        check_dataset(dataset)
        fill_dataset(self._replace("maps", name), dataset, design=design)
        L.mark_nexus_parent(self._file, self._file["maps"], name)
        self._changed()

    def write_region_map(self, name, region_map) -> None:
        """Store a grasp-region map over the contact positions: ``/regions/<name>``.

        Parameters
        ----------
        name : str
            Group name.
        region_map : codesign.planning.GraspRegionMap
            Anything with ``to_dataset() -> xarray.Dataset`` on the axes ``s1``, ``s2``.
        """
        name = L.check_name("write_region_map", "name", name)
        dataset = region_map.to_dataset()
        check_dataset(dataset, "write_region_map")
        self._writable().require_group("regions")
        fill_dataset(self._replace("regions", name), dataset)
        L.mark_nexus_parent(self._file, self._file["regions"], name)
        self._changed()

    @staticmethod
    def _k(plan) -> int:
        """Contacts per combination of a plan (its best grasp's, or the table's columns)."""
        if plan.best is not None:
            return len(plan.best.s)
        shape = np.shape(plan.combinations)
        return int(shape[1]) if len(shape) == 2 else 0

    def write_plan(self, scenario, plan, design: str = "") -> None:
        """Store Algorithm 6.2's outcome for one object: ``/plan/<object>``.

        Parameters
        ----------
        scenario : str
            The object (written with :meth:`write_object` first).
        plan : codesign.planning.PlanResult
            Every combination's status and message, the force stage's bound and
            the verified total force [N²], the best grasp.
        design : str
            The design id the best grasp was stored as (``""`` if none).
        """
        name = self._scenario(scenario)
        f = self._writable()
        plans = f.require_group("plan")
        if name in plans:
            if not self.resumed:
                raise ResultsError(f"ResultsWriter: /plan/{name} is already written")
            del plans[name]
        g = plans.create_group(name)
        best = plan.best
        for key, value in (("success", bool(plan.success)), ("reason", single_line(plan.reason)),
                           ("mode", str(plan.mode)), ("n_solves", int(plan.n_solves)),
                           ("design", str(design)),
                           ("best", -1 if best is None else int(best.combination))):  # fmt: skip
            g.attrs[key] = value
        indices = np.asarray(plan.combinations, dtype=np.int64).reshape(-1, self._k(plan))
        L.scale(g, "combination", np.arange(indices.shape[0], dtype=np.int64), "1")
        L.scale(g, "contact", np.arange(indices.shape[1], dtype=np.int64), "1")
        on = {"dims": ("combination",)}
        L.put(g, "indices", indices, "1", dims=("combination", "contact"))
        L.put(g, "status", np.asarray(plan.status, dtype=str), "", **on)
        L.put(g, "message", np.array([single_line(m) for m in plan.message], dtype=str), "",
              **on)  # fmt: skip
        L.put(g, "force_bound", np.asarray(plan.force_bound, dtype=float), "N^2", **on)
        L.put(g, "total_force", np.asarray(plan.total_force, dtype=float), "N^2", **on)
        best_s = np.full(indices.shape[1], np.nan) if best is None else np.asarray(best.s, float)
        L.put(g, "best_s", best_s, "1", dims=("contact",))
        self._changed()

    def write_refinement(self, refined, designs: Mapping[int, str] | None = None) -> None:
        """Store the refinement's outcome per object: ``/refinement``.

        Every scenario of the refined design is recorded — served or not — with
        its object, combination, verdict and why, so a study that cannot serve
        all its objects says precisely which and why (no design is written for
        an unserved scenario).

        Parameters
        ----------
        refined : codesign.synthesis.RefinedDesign
        designs : mapping, optional
            Scenario position in ``refined.scenarios`` → the design id it was stored as.
        """
        designs = dict(designs or {})
        f = self._writable()
        if "refinement" in f:
            if not self.resumed:
                raise ResultsError("ResultsWriter: /refinement is already written")
            del f["refinement"]
        g = f.create_group("refinement")
        for key, value in (("method", refined.method), ("status", refined.status),
                           ("message", single_line(refined.message, 2000)),
                           ("success", bool(refined.success)), ("cell", int(refined.cell)),
                           ("worst_margin", float(refined.worst_margin)),
                           ("iterations", int(refined.iterations)),
                           ("objective", str(getattr(refined, "objective", ""))),
                           ("active_terms", single_line(
                               "; ".join(getattr(refined, "active", ())), 2000))):  # fmt: skip
            g.attrs[key] = value
        cases = refined.scenarios
        L.scale(g, "scenario", np.arange(len(cases), dtype=np.int64), "1")
        on = {"dims": ("scenario",)}
        L.put(g, "object", np.array([c.object_name for c in cases], dtype=str), "", **on)
        L.put(g, "combination", np.array([c.combination for c in cases], dtype=np.int64), "1",
              **on)  # fmt: skip
        L.put(g, "success", np.array([bool(c.success) for c in cases], dtype=bool), "1", **on)
        L.put(g, "message", np.array([single_line(c.message) for c in cases], dtype=str), "",
              **on)  # fmt: skip
        L.put(g, "margin", np.array([float(c.margin) for c in cases], dtype=float), "1", **on)
        L.put(g, "decay_rate", np.array([float(c.decay_rate) for c in cases], dtype=float),
              "1/s", **on)  # fmt: skip
        L.put(g, "design", np.array([designs.get(i, "") for i in range(len(cases))], dtype=str),
              "", **on)  # fmt: skip
        self._changed()

    def write_timings(self, timings: Mapping[str, float] | None = None, /, **named: float) -> None:
        """Store (or replace) named wall times [s]: ``/timings/<name>``."""
        items = {**(timings or {}), **named}
        g = self._writable()["timings"]
        for key, value in items.items():
            key = L.check_name("write_timings", "name", key)
            seconds = float(value)
            if not (math.isfinite(seconds) and seconds >= 0):
                raise ResultsError(
                    f"write_timings: {key} must be finite and >= 0 [s], got {value!r}"
                )
            if key in g:
                del g[key]
            L.put(g, key, seconds, "s")
        self._changed()
