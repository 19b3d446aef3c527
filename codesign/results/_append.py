"""Appending maps to an existing results file (private; re-exported by :mod:`codesign.results`).

``codesign map`` adds a gain section or a grasp-region map to a file that a run
has already finished (a complete file is closed to :class:`ResultsWriter`). The
map is computed first by the caller; only then is the file taken, by the same
crash-safe path as the writer's (:mod:`codesign.results._storage`): the
writer's lock (the journal ``<file>.journal``) is acquired, so a run writing the
file meanwhile makes it fail at once with one line; the file is read into
memory, the group written there in exactly the layout of
:meth:`ResultsWriter.write_map` (axes as HDF5 dimension scales, a ``units``
attribute on every dataset, NeXus ``NXdata`` attributes), and the whole image
committed by an atomic rename. A process killed at any point leaves the file
exactly as it was or with the complete new map, never half of it. The file's
``status`` and an unfinished run's journal are left as they are (the journal's
units still fold in on resume); a journal created just for the lock is removed.

Import convention::

    import codesign as cds
    cds.results.append_map("results/x.h5", "design0_kps_kds", gain_map, design="design0")
"""

from __future__ import annotations

import os
from pathlib import Path

from codesign.errors import ResultsError
from codesign.results import _layout as L
from codesign.results import _storage as S
from codesign.results._design import check_dataset, fill_dataset

__all__ = ["MAPS", "REGIONS", "append_map", "append_region_map"]

MAPS = "maps"
"""Group of the gain-space stability maps (``/maps/<name>``)."""
REGIONS = "regions"
"""Group of the grasp-region maps over the contact positions (``/regions/<name>``)."""


def _append(path, parent: str, name: str, dataset, overwrite: bool, owner: str, **attrs) -> str:
    path = Path(path)
    name = L.check_name(owner, "name", name)
    check_dataset(dataset, owner)
    if not os.access(path, os.R_OK | os.W_OK):  # the commit's rename would not ask
        why = "no such file"
        if path.exists():
            why = "read-only file system" if _read_only(path) else "permission denied"
        raise ResultsError(f"{owner}: cannot open {path} for writing: {why}")
    journal = S.Journal.acquire(path)  # ResultsError: a run is writing the file
    ours = journal.empty  # created for the lock: removed again
    try:
        S.remove_temporaries(path)
        try:
            f = S.memory_file(path.read_bytes())
        except OSError as exc:
            raise ResultsError(f"{owner}: cannot open {path} for writing: {exc}") from exc
        with f:
            group = f.require_group(parent)
            if name in group:
                if not overwrite:
                    raise ResultsError(
                        f"{owner}: {path} already has /{parent}/{name}; pass overwrite=True to "
                        "replace it"
                    )
                del group[name]
            fill_dataset(group.create_group(name), dataset, **attrs)
            L.mark_nexus_parent(f, group, name)
            S.commit_image(f, path)  # the old file or the new one, whatever happens
    finally:
        journal.release(remove=ours)
    return name


def _read_only(path: Path) -> bool:
    """Whether ``path`` lies on a file system mounted read-only."""
    try:
        return bool(os.statvfs(path).f_flag & os.ST_RDONLY)
    except (OSError, AttributeError):
        return False


def append_map(path, name: str, gain_map, *, design: str = "", overwrite: bool = False) -> str:
    """Append a gain map to ``/maps/<name>`` of an existing results file.

    Parameters
    ----------
    path : str or Path
        The results file (complete or not; a run writing it makes this fail).
    name : str
        Group name under ``/maps``.
    gain_map : codesign.maps.GainMap
        Anything with ``to_dataset() -> xarray.Dataset``.
    design : str
        The design the map goes through.
    overwrite : bool
        Replace an existing map of that name; otherwise it is an error.

    Returns
    -------
    str
        The map's name.

    Raises
    ------
    codesign.errors.ResultsError
        The name exists (without ``overwrite``), the dataset is malformed, the
        file cannot be opened for writing, or a run is writing it.
    """
    design = L.check_name("append_map", "design", design) if design else ""
    return _append(path, MAPS, name, gain_map.to_dataset(), overwrite, "append_map",
                   design=design)  # fmt: skip


def append_region_map(path, name: str, region_map, *, overwrite: bool = False) -> str:
    """Append a grasp-region map (:class:`codesign.planning.GraspRegionMap`) to ``/regions/<name>``.

    Parameters
    ----------
    path : str or Path
        The results file (or any HDF5 file; a run writing it makes this fail).
    name : str
        Group name under ``/regions``.
    region_map : codesign.planning.GraspRegionMap
        Anything with ``to_dataset() -> xarray.Dataset`` on the axes ``s1``, ``s2``.
    overwrite : bool
        Replace an existing map of that name; otherwise it is an error.

    Returns
    -------
    str
        The map's name.
    """
    return _append(path, REGIONS, name, region_map.to_dataset(), overwrite, "append_region_map")
