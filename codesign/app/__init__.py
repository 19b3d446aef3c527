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
  ``codesign report`` (one HTML page); :mod:`~codesign.app.export`: ``codesign export``;
- :mod:`~codesign.app.thresholds`: seed 001's trapezoid threshold study;
- :mod:`~codesign.app.demo`: the numerical core's report (``python -m codesign.app.demo``).

Import convention::

    import codesign as cds
    outcome = cds.app.run_study(cds.study.load("studies/whole_arm_ellipse.toml"))
    model, point, shape = cds.app.design_point(outcome.path, "design0")
"""

from __future__ import annotations

from codesign.app.compose import synthesis_spec
from codesign.app.export import export_tables
from codesign.app.figures import write_figures
from codesign.app.maps import compute_map, compute_region_map
from codesign.app.plan import plan_study
from codesign.app.report import write_report
from codesign.app.run import RunOutcome, run_study
from codesign.app.show import design_summary, simulation_report, summary
from codesign.app.stored import design_point, simulate_design

__all__ = [
    "RunOutcome",
    "compute_map",
    "compute_region_map",
    "design_point",
    "design_summary",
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
