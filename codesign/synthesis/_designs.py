"""The designs stage of a run: each design's simulation and gain maps as work units
(private; re-exported by :mod:`codesign.synthesis`).

After the refinement, every stored design is simulated (the nonlinear simulation
of :class:`codesign.stability.Simulator`) and the study's gain-space maps are
computed through it (:func:`codesign.maps.framed_section`, one per section
and frame). These are independent of each other, so they run as work units on
the run's executor (:mod:`codesign.parallel`) — in parallel on a pool or a Dask
cluster — with the solvers each worker already holds from the NLP stage
(:func:`codesign.synthesis.solvers_for`: the model is built once per process).
A unit is a description (the design's grasp point and the map's axes, frame and
grid); its output is what the parent stores, in canonical order, so the results
file does not depend on where or in which order the units ran.

Import convention::

    import codesign as cds
    from codesign.synthesis import MapUnit, SimulationUnit, design_unit
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from codesign._runtime.capture import captured
from codesign.maps import framed_section
from codesign.model import GraspPoint

__all__ = ["DesignOutput", "MapUnit", "SimulationUnit", "design_unit"]


@dataclass(frozen=True, eq=False)
class SimulationUnit:
    """Simulate one design from its grasp (a unit of :func:`design_unit`).

    Attributes
    ----------
    point : codesign.model.GraspPoint
        The design's grasp, ``tau_star`` set.
    """

    point: GraspPoint


@dataclass(frozen=True, eq=False)
class MapUnit:
    """One gain section through a design (a unit of :func:`design_unit`).

    Attributes
    ----------
    point : codesign.model.GraspPoint
        The design's grasp.
    axes : (str, str)
        The two gains of the section.
    frame : {"certified", "stable", "auto"}
        How its axes are framed (:func:`codesign.maps.framed_section`).
    resolution : int
        Grid points per axis.
    span : float or (float, float)
        Fallback half-range relative to the design's gains [-].
    search : ((float, float), (float, float))
        The study's gain bounds of the two axes, where the framing searches the
        region's edges [gain units].
    """

    point: GraspPoint
    axes: tuple
    frame: str
    resolution: int
    span: Any
    search: tuple


@dataclass(frozen=True, eq=False)
class DesignOutput:
    """What a unit of :func:`design_unit` returns.

    Attributes
    ----------
    value : SimulationResult or GainMap or None
        The simulation or the map; None when the simulation raised.
    error : str
        Why the simulation raised (empty otherwise); recorded with the design.
    log : str
        What the solvers printed meanwhile (for the results file's ``/log``).
    """

    value: Any
    error: str
    log: str


def design_unit(solvers, unit: SimulationUnit | MapUnit) -> DesignOutput:
    """Executor entry point: simulate a design or compute one map with the worker's model.

    Parameters
    ----------
    solvers
        The process's solvers of the study (``setup=build_solvers``).
    unit : SimulationUnit or MapUnit

    Returns
    -------
    DesignOutput
        A simulation that raises ``RuntimeError`` or ``ValueError`` is recorded,
        not fatal; a map that raises propagates (as a failed unit).
    """
    value, error = None, ""
    with captured() as out:
        if isinstance(unit, SimulationUnit):
            try:
                value = solvers.simulator.run(unit.point)
            except (RuntimeError, ValueError) as exc:
                error = str(exc)
        else:
            value = framed_section(solvers.model, unit.point, unit.axes, frame=unit.frame,
                                   resolution=unit.resolution, span=unit.span,
                                   search=unit.search)  # fmt: skip
    return DesignOutput(value, error, out.text)
