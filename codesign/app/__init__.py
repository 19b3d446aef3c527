"""The application floor: the only code that knows study, library and results together.

Below it, the library's floors each do one step of the pipeline and know nothing
of study files or results files; above it, :mod:`codesign.cli` only parses and
dispatches. One module per job:

- :mod:`~codesign.app.compose`: a study as the library's specs (scenarios, gain
  bounds, NLP and planning options, the synthesis spec) — composed once;
- :mod:`~codesign.app.run`: ``codesign run`` — Algorithm 6.1 on an executor,
  every work unit written as it finishes, resumable (:func:`run_study`);
- :mod:`~codesign.app.stored`: a stored design rebuilt from its file and checked
  against the stored matrices (:func:`design_point`), and simulated;
- :mod:`~codesign.app.show`: the text reports of ``show`` and ``simulate``;
- :mod:`~codesign.app.plan`: ``codesign plan`` (Algorithm 6.2 for a study's gripper);
- :mod:`~codesign.app.maps`: ``codesign map`` (a gain section or a grasp-region
  map through a stored design, appended to its file);
- :mod:`~codesign.app.figures`: ``codesign plot``; :mod:`~codesign.app.report`:
  ``codesign report`` (one HTML page); :mod:`~codesign.app.export`: ``codesign export``
  (CSV tables, a design's linear model as ``.npz``/``.mat``);
- :mod:`~codesign.app.studies`: ``codesign studies`` and ``codesign init`` (the
  shipped studies and topologies, listed and copied);
- :mod:`~codesign.app.thresholds`: the natural-compliance paper's trapezoid threshold study;
- :mod:`~codesign.app.demo`: the numerical core's report (``python -m codesign.app.demo``).

Import convention::

    import codesign as cds
    outcome = cds.app.run_study(cds.study.load("studies/whole_arm_ellipse.toml"))
    model, point, shape = cds.app.design_point(outcome.path, "design0")
"""

from __future__ import annotations

import importlib

_HOME = {
    "RunOutcome": "run",
    "compute_map": "maps",
    "compute_region_map": "maps",
    "design_point": "stored",
    "design_summary": "show",
    "export_linear": "export",
    "export_tables": "export",
    "plan_study": "plan",
    "run_study": "run",
    "simulate_design": "stored",
    "simulation_report": "show",
    "summary": "show",
    "synthesis_spec": "compose",
    "write_figures": "figures",
    "write_report": "report",
}
"""The module of :mod:`codesign.app` each public name lives in (imported on first use:
``codesign run`` never loads matplotlib, ``codesign plot`` never loads the runner)."""

__all__ = [
    "RunOutcome",
    "compute_map",
    "compute_region_map",
    "design_point",
    "design_summary",
    "export_linear",
    "export_tables",
    "plan_study",
    "run_study",
    "simulate_design",
    "simulation_report",
    "summary",
    "synthesis_spec",
    "write_figures",
    "write_report",
]


def __getattr__(name: str):
    """Import the module of a public name on first use (PEP 562)."""
    if name in _HOME:
        value = getattr(importlib.import_module(f"{__name__}.{_HOME[name]}"), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted([*globals(), *_HOME])
