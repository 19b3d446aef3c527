"""Results files: one self-describing HDF5 file per study run (h5py), written and read back.

DESIGN.md "Results" and STYLE.md §7. The layout — every group, dataset, shape,
dtype and unit — is documented in ``results/README.md``. In short:

- root attributes ``format_version``, ``codesign_version``, ``git_hash``,
  ``study_toml`` (verbatim), ``study_name``, ``created`` (ISO 8601 UTC) and
  ``status`` (``running`` → ``complete`` | ``failed: <reason>``);
- ``/object/<name>`` boundary samples and mass properties, ``/combinations/<name>``
  the combinations and their force stage, ``/feasibility`` the combination ×
  cell tables (one entry per work unit, with a ``done`` mask),
  ``/designs/<id>`` the designs with their linearisation and per-contact data,
  ``/maps/<name>`` the stability maps (axes are HDF5 dimension scales),
  ``/regions/<name>`` the grasp-region maps over the two contact positions,
  ``/timings`` named wall times;
- every dataset has a ``units`` attribute (``"1"`` dimensionless, ``""`` labels;
  a string array gives one unit per entry of the trailing axes) and named axes:
  HDF5 dimension scales in its group (``gain``, ``dimension``, ``coordinate``,
  ``contact``, ``combination``, ``cell``, ``sample``, …), so every group opens in
  xarray (engine h5netcdf) with named dimensions and coordinates; maps and
  region maps are NeXus ``NXdata`` groups (h5web, silx plot them);
- designs store the classical quality of their contacts beside the stability
  margin: ``force_closure`` and the Ferrari–Canny ``epsilon``.

:class:`ResultsWriter` writes crash-safely: the file on disk is never modified in
place. The writer holds it in memory and *commits* it — a complete image written
beside it, synced, and renamed over it — at creation, on resume, once the
feasibility tables exist, periodically (at least 10 s apart, and taking at most
5 % of the run's time) and when it closes; between commits every chunk of work units and every
batch of solver log lines is first appended to the journal ``<file>.journal``
(checksummed records, synced one by one), which is also the writer's lock. A
killed writer thus leaves its last commit intact plus a journal whose valid
records :meth:`ResultsWriter.resume` (and :func:`open`, in memory) fold back in.
The status says ``complete`` only after :meth:`ResultsWriter.complete`, so a
killed run never looks finished. Work units are stored at their (combination,
cell) in preallocated tables, so a resumed file equals an uninterrupted one (up
to timings and timestamps).
:func:`open` returns a :class:`ResultsFile` with typed, frozen views;
:func:`append_map` and :func:`append_region_map` add a map to a finished file by
the same lock and atomic commit; :func:`remove_stale_journal` deletes the journal a
writer killed after its last commit left beside a complete file;
:func:`export_csv` writes the feasibility tables and the designs as CSV.
This package is the only code of codesign that touches h5py.

Import convention::

    import codesign as cds
    from codesign.results import ResultsWriter

    with ResultsWriter("results/x.h5", study.source_text, study.name) as out:
        ...
        out.complete()
    with cds.results.open("results/x.h5") as res:
        res.designs["best"].Kp, res.maps["best_kpas_kdas"].to_xarray()
"""

from __future__ import annotations

from codesign.results._append import MAPS, REGIONS, append_map, append_region_map
from codesign.results._export import NOT_COMPUTED, export_csv
from codesign.results._layout import FORMAT_VERSION
from codesign.results._reader import IncompleteResultsWarning, ResultsFile, open
from codesign.results._storage import remove_stale_journal
from codesign.results._units import RESERVED_NAMES, FeasibilityRow
from codesign.results._views import (
    CombinationsView,
    ContactsView,
    DesignView,
    FeasibilityTable,
    FeasibilityView,
    MapView,
    ObjectView,
    PlanView,
    RefinementView,
    RegionView,
    SimulationView,
    map_dataset,
)
from codesign.results._writer import ResultsWriter

__all__ = [
    "FORMAT_VERSION",
    "MAPS",
    "NOT_COMPUTED",
    "REGIONS",
    "RESERVED_NAMES",
    "CombinationsView",
    "ContactsView",
    "DesignView",
    "FeasibilityRow",
    "FeasibilityTable",
    "FeasibilityView",
    "IncompleteResultsWarning",
    "MapView",
    "ObjectView",
    "PlanView",
    "RefinementView",
    "RegionView",
    "ResultsFile",
    "ResultsWriter",
    "SimulationView",
    "append_map",
    "append_region_map",
    "export_csv",
    "map_dataset",
    "open",
    "remove_stale_journal",
]
