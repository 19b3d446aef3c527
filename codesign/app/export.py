"""``codesign export``: a results file's tables as CSV for spreadsheets and pandas.

Import convention::

    import codesign as cds
    paths = cds.app.export.export_tables("results/whole_arm_ellipse.h5", "results/csv")
"""

from __future__ import annotations

from pathlib import Path

from codesign import results as results_io

__all__ = ["export_tables"]


def export_tables(path, out_dir) -> list[Path]:
    """Write the feasibility table(s) and the designs of a results file as CSV.

    One row per (object, combination, cell) and one per design, units in the
    column headers, empty cells where a value does not exist and a status column
    saying why (:func:`codesign.results.export_csv`).

    Returns
    -------
    list of Path
        The files written.
    """
    return results_io.export_csv(path, out_dir)
