"""Study files: the TOML schema of a design study, loaded and validated into frozen dataclasses.

A study file (TOML, SI units) has one table per concern; each maps 1:1 onto a
frozen dataclass with a docstring per field and real defaults, validated on
creation (``__post_init__``), so a hand-built :class:`Study` is checked exactly
like a loaded one:

==============  ====================  ==========================================
table           dataclass             content
==============  ====================  ==========================================
``[object]``    :class:`ObjectSpec`   shape, parameters, pose, density or mass
``[[object]]``  one per entry         several objects: one gripper for them all
``[contact]``   :class:`ContactSpec`  law, material, damping, force limits
``[gripper]``   :class:`GripperSpec`  topology, options, dimension bounds, grid
``[control]``   :class:`ControlSpec`  PD structure, stability mode, gain bounds
``[loads]``     :class:`LoadsSpec`    external force and moment, gravity
``[search]``    :class:`SearchSpec`   boundary samples, k, pre-selection, mode
``[solver]``    :class:`SolverSpec`   CasADi ``nlpsol`` / IPOPT options, verbatim
``[maps]``      :class:`MapsSpec`     stability-map cross-sections, resolution
``[output]``    :class:`OutputSpec`   HDF5 path, figure folder, chunk size
==============  ====================  ==========================================

Top-level keys ``name`` and ``description`` are allowed. ``[object]``,
``[contact]`` and ``[gripper]`` are required; the other tables have defaults.
Every error is a :class:`~codesign.errors.StudyError` that starts with the file
name: a missing or unreadable file, invalid TOML (with tomllib's line and
column), or an :class:`InvalidStudyKey` naming the dotted key, the value and the
reason, e.g. ``studies/x.toml: contact.nu = 0.7: Poisson ratio must be in (-1,
0.5] [-]``. Unknown keys get a "did you mean" suggestion.
Entries of ``[[object]]`` are addressed ``object[0]``, ``object[1]``, … (0-based).

Loading resolves every default into a canonical form: all the topology's
dimensions appear in :attr:`GripperSpec.dimensions`, ``search.k``,
``maps.sections``, ``output.path`` and the study ``name`` are filled in, and
input paths (a CSV contour, a user topology module) are made absolute relative to
the study file. :func:`dumps` writes that canonical form back as TOML, and
``loads(dumps(s)) == s``. The verbatim file text is kept in
:attr:`Study.source_text` (for the results file).

Loading also bounds the work a study asks for (errors: objects × P(samples, k)
× cells co-design solves ≤ :data:`MAX_SOLVES`, map points per design ≤
:data:`MAX_MAP_POINTS`, each with the estimate in the message), tries the
solver options that load a library in a child process, and runs a topology
*module* (a path) first in a child process, so that one that raises, exits or
crashes is one error. Values outside their plausible physical range
(:data:`PLAUSIBLE_RANGES`: a 300 m link, G = 0.5 Pa, a density of 0.95 kg/m³ —
values in mm, MPa, g/cm³) are not errors: :attr:`Study.warnings` lists them.

The implementation is split by concern (private modules, re-exported here):
``_checks`` (errors, value checks, TOML literals), ``_bounds`` (work bounds and
plausible ranges), ``_tables`` (object, contact, gripper), ``_options``
(control, loads, search, solver, maps, output) and ``_study`` (the Study,
loading and writing).

Import convention::

    import codesign as cds
    from codesign import study

    s = study.load("studies/whole_arm_ellipse.toml")
    shape, law, topology = s.objects[0].build_shape(), s.contact.build_law(), s.topology
"""

from __future__ import annotations

from codesign.study._bounds import (
    MAX_CELLS,
    MAX_MAP_POINTS,
    MAX_RESOLUTION,
    MAX_SAMPLES,
    MAX_SOLVES,
    PLAUSIBLE_RANGES,
)
from codesign.study._checks import (
    MAX_MAGNITUDE,
    MAX_NAME_LENGTH,
    MAX_NESTING,
    MAX_STRING_LENGTH,
    MAX_STUDY_BYTES,
    MIN_MAGNITUDE,
    InvalidStudyKey,
)
from codesign.study._family import MAX_FAMILY, FamilySpec
from codesign.study._options import (
    SEARCH_MODES,
    STABILITY_MODES,
    ControlSpec,
    LoadsSpec,
    MapsSpec,
    OutputSpec,
    SearchSpec,
    SolverSpec,
)
from codesign.study._study import Study, canonical, dumps, load, loads
from codesign.study._tables import LAWS, SHAPES, ContactSpec, DimensionSpec, GripperSpec, ObjectSpec

__all__ = [
    "LAWS",
    "MAX_CELLS",
    "MAX_FAMILY",
    "MAX_MAGNITUDE",
    "MAX_MAP_POINTS",
    "MAX_NAME_LENGTH",
    "MAX_NESTING",
    "MAX_RESOLUTION",
    "MAX_SAMPLES",
    "MAX_SOLVES",
    "MAX_STRING_LENGTH",
    "MAX_STUDY_BYTES",
    "MIN_MAGNITUDE",
    "PLAUSIBLE_RANGES",
    "SEARCH_MODES",
    "SHAPES",
    "STABILITY_MODES",
    "ContactSpec",
    "ControlSpec",
    "DimensionSpec",
    "FamilySpec",
    "GripperSpec",
    "InvalidStudyKey",
    "LoadsSpec",
    "MapsSpec",
    "ObjectSpec",
    "OutputSpec",
    "SearchSpec",
    "SolverSpec",
    "Study",
    "canonical",
    "dumps",
    "load",
    "loads",
]
