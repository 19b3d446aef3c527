"""A stored design rebuilt from its results file and checked against what the file stores.

A results file (:mod:`codesign.results`, layout in ``results/README.md``) holds
the verbatim study TOML, the objects and the designs. :func:`design_point`
rebuilds a stored design as model inputs — the
:class:`~codesign.model.GraspModel` from the study TOML (topology, contact law,
controller), the :class:`~codesign.model.GraspPoint` from the design group
(dimensions, ``q*``, gains, loading slopes, contact points, normals and
curvature, ``τ*``) and the object group (mass, inertia, wrench, gravity) — and
checks that its linearisation reproduces the stored ``D``, ``Kp``, ``Kd`` and
equilibrium residual (:class:`~codesign.errors.VerificationError` if not).
:func:`simulate_design` simulates it nonlinearly from the file alone.

A results file is data, and may come from someone else: rebuilding its study
imports nothing beyond this package unless trusted. A study that names its
topology by name (``"whole_arm_2r"``) is rebuilt from the package and the
file; one that names a topology *module* by path — or sets solver options that
load libraries or files — is refused (:class:`~codesign.errors.ResultsError`)
unless ``trust=True`` or inside :func:`trusting` (the CLI's ``--trust``).

A run stores the text of a topology module given by path in its file
(:func:`topology_record`; root attributes ``topology_path``, ``topology_source``),
so a trusted file rebuilds its designs on a machine where that path does not
exist: :func:`load_study` then imports the stored copy (written to a private
temporary folder) instead.

Import convention::

    import codesign as cds
    model, point, shape = cds.app.stored.design_point("results/whole_arm_ellipse.h5", "design0")
"""

from __future__ import annotations

import atexit
import contextlib
import contextvars
import hashlib
import shutil
import tempfile
import tomllib
from collections.abc import Iterator
from pathlib import Path

import numpy as np

import gripper_topologies
from codesign import results as cres
from codesign import study as cstudy
from codesign.app._text import printable
from codesign.errors import ResultsError, StudyError, VerificationError
from codesign.model import ContactGeometry, GraspModel, GraspPoint
from codesign.stability import Simulator

__all__ = [
    "check_trust",
    "design_point",
    "load_study",
    "simulate_design",
    "topology_record",
    "trusting",
    "untrusted_code",
]

_REL_TOL = 1e-8
"""Relative tolerance of the rebuilt D, Kp, Kd against the stored ones [-]."""


_TRUST: contextvars.ContextVar[bool] = contextvars.ContextVar("codesign_trust", default=False)

_UNTRUSTED_SOLVER_KEYS = ("ipopt.hsllib", "ipopt.pardisolib", "ipopt.option_file_name",
                          "ipopt.output_file", "compiler")  # fmt: skip
"""``[solver]`` keys of a stored study that name a library to load, a file to read or write,
or a compiler to run: honoured only for a trusted file. (``jit`` is not one: it is a
boolean that compiles this package's own NLPs with the user's ``$CC`` into the user's
cache, nothing the file names.)"""


@contextlib.contextmanager
def trusting(trust: bool = True) -> Iterator[None]:
    """Within the block, rebuild studies of results files as if ``trust=trust`` were given.

    The CLI's ``--trust`` wraps a verb in ``trusting(True)``; calls that pass
    ``trust=`` explicitly are not affected.
    """
    token = _TRUST.set(bool(trust))
    try:
        yield
    finally:
        _TRUST.reset(token)


def untrusted_code(text: str) -> str | None:
    """What a stored study TOML would run or load beyond this package, or None.

    A topology module named by path (``gripper.topology``: the file is imported and
    run), or ``[solver]`` options that load a library, read or write a file, or run a
    compiler. Topologies named by name are this package's own and need no trust.
    The text is parsed, not validated (nothing is built).
    """
    try:
        data = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, TypeError):
        return None  # the study does not load at all; loading it says why
    gripper = data.get("gripper")
    topology = gripper.get("topology") if isinstance(gripper, dict) else None
    if isinstance(topology, str) and gripper_topologies.is_path(topology):
        return (f"its study's gripper.topology is the Python module {printable(repr(topology))},"
                " which rebuilding a design imports and runs")  # fmt: skip
    solver = data.get("solver")
    for key in _UNTRUSTED_SOLVER_KEYS if isinstance(solver, dict) else ():
        if key in solver:
            return (f"its study's [solver] sets {key!r} = {printable(repr(solver[key]))}, which "
                    "makes the solver load, read, write or compile files")  # fmt: skip
    return None


def topology_record(study: cstudy.Study) -> tuple[str, str] | None:
    """``(path, source)`` of the study's topology module given by path, or None.

    What a run stores in its results file (:class:`codesign.results.ResultsWriter`'s
    ``topology``): the module's absolute path and its text, read as UTF-8.

    Raises
    ------
    codesign.errors.StudyError
        The module cannot be read (it was loaded a moment ago: it moved or changed).
    """
    module = study.topology_module
    if module is None:
        return None
    try:
        return str(module), module.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise StudyError(f"{study.path}: gripper.topology = {str(module)!r}: cannot read the "
                         f"module to store it in the results file: {exc}") from None  # fmt: skip


_STORED_COPIES: dict[tuple[str, str], Path] = {}
"""The stored topology sources written out by this process: (name, sha256) -> file."""


def _stored_copy(name: str, source: str) -> Path:
    """A file holding ``source`` under ``name``, in a private folder removed at exit."""
    key = (name, hashlib.sha256(source.encode("utf-8")).hexdigest())
    path = _STORED_COPIES.get(key)
    if path is None or not path.is_file():
        folder = Path(tempfile.mkdtemp(prefix="codesign-topology-"))  # mode 0700
        atexit.register(shutil.rmtree, folder, ignore_errors=True)
        path = folder / name
        path.write_text(source, encoding="utf-8")
        _STORED_COPIES[key] = path
    return path


def _stored_topology(res: cres.ResultsFile, text: str, base: Path) -> Path | None:
    """The stored copy of the study's topology module when its path does not exist, or None."""
    source = res.topology_source
    if source is None:
        return None
    try:
        named = tomllib.loads(text).get("gripper", {}).get("topology")
    except (tomllib.TOMLDecodeError, AttributeError):
        return None
    if not (isinstance(named, str) and gripper_topologies.is_path(named)):
        return None
    if (base / named).is_file():  # an absolute path stays itself
        return None
    name = Path(named).name if named.endswith(".py") else "topology.py"
    return _stored_copy(name, source)


def _refusal(res: cres.ResultsFile, why: str) -> ResultsError:
    stored = " (the file stores its source)" if res.topology_source is not None else ""
    return ResultsError(f"{res.path}: {why}{stored}; pass --trust (trust=True) only if you "
                        "trust this file and that code")  # fmt: skip


def check_trust(path, *, trust: bool | None = None) -> None:
    """Refuse (ResultsError) a results file whose study would run code, unless trusted.

    What :func:`load_study` checks, for a file by path: the CLI asks it before a verb
    that rebuilds designs, so that the refusal is the verb's answer (exit 2) even where
    the verb would otherwise note a failed rebuild and go on.
    """
    if _TRUST.get() if trust is None else trust:
        return
    with cres.open(path, warn=False) as res:
        why = untrusted_code(res.study_toml)
        if why is not None:
            raise _refusal(res, why)


def load_study(res: cres.ResultsFile, study_dir=None, *, trust: bool | None = None) -> cstudy.Study:
    """The study stored verbatim in a results file (relative paths resolved at ``study_dir``).

    Parameters
    ----------
    res : codesign.results.ResultsFile
    study_dir : path-like, optional
        Directory the study's relative paths are resolved against; default the
        current directory.
    trust : bool, optional
        Allow a study that would run code named in the file (:func:`untrusted_code`:
        a topology module given by path, library-loading solver options). Default: as
        set by :func:`trusting` (off unless the CLI's ``--trust`` was given). A
        study naming its topology by name never needs it. A trusted study whose
        topology module's path does not exist (resolved at ``study_dir``) imports
        the copy of it stored in the file, if the file has one.

    Raises
    ------
    codesign.errors.ResultsError
        An empty study TOML, or an untrusted file whose study would run code.
    codesign.errors.StudyError
        The stored study does not load.
    """
    text = res.study_toml
    if not isinstance(text, str) or not text.strip():
        raise ResultsError(
            f"{res.path}: the root attribute study_toml is empty; the model cannot be rebuilt"
        )
    if not (_TRUST.get() if trust is None else trust):
        why = untrusted_code(text)
        if why is not None:
            raise _refusal(res, why)
    base = Path.cwd() if study_dir is None else Path(study_dir)
    copy = _stored_topology(res, text, base)
    source = f"{res.path} (study_toml)" + (", the topology module stored in it" if copy else "")
    return cstudy.loads(text, source=source, base_dir=base, topology_file=copy)


def _model_for(study: cstudy.Study, controller: str, cache: dict | None = None) -> GraspModel:
    if cache is not None and controller in cache:
        return cache[controller]
    model = GraspModel(study.topology, study.contact.build_law(), controller)
    if cache is not None:
        cache[controller] = model
    return model


def _relative_error(new: np.ndarray, stored: np.ndarray) -> float:
    scale = float(np.linalg.norm(stored))
    return float(np.linalg.norm(new - stored)) / (scale if scale > 0 else 1.0)


def _check_rebuilt(model: GraspModel, point: GraspPoint, d, path) -> None:
    """The rebuilt point's linearisation must reproduce the stored one."""
    lin = model.linearize(point)
    why = "the study TOML or codesign changed since the file was written"
    for name in ("D", "Kp", "Kd"):
        err = _relative_error(getattr(lin, name), np.asarray(getattr(d, name)))
        if not err <= _REL_TOL:
            raise VerificationError(
                f"design_point: design {d.id!r} of {path}: {name} rebuilt from the file differs "
                f"from the stored {name} by {err:.2e} (relative, tolerance {_REL_TOL:g}); {why}"
            )
    stored = np.asarray(d.equilibrium_residual, dtype=float)
    ok = np.isfinite(stored) & np.isfinite(lin.residual)
    forces = np.asarray(d.contacts.force, dtype=float)
    scale = max(1.0, float(np.nanmax(np.abs(forces), initial=0.0)))
    diff = float(np.max(np.abs(lin.residual[ok] - stored[ok]), initial=0.0))
    if not diff <= _REL_TOL * scale:
        raise VerificationError(
            f"design_point: design {d.id!r} of {path}: the equilibrium residual rebuilt from the "
            f"file differs from the stored one by {diff:.2e} N or N·m (object loads: "
            f"/object/{d.scenario or '?'} or the study's [loads]); {why}"
        )


def _object_spec(study: cstudy.Study, scenario: str):
    if scenario:
        return next((o for o in study.objects if o.name == scenario), None)
    return study.objects[0] if len(study.objects) == 1 else None


def _design_point(res, design_id, study, model_cache: dict | None, check: bool):
    """The design's model, point and shape; ``model_cache`` (controller → model) is shared
    by the figures of one file, None builds the model."""
    key = str(design_id)
    designs = res.designs
    if key not in designs:
        raise ResultsError(
            f"design_point: {res.path} has no design {key!r}; its designs are {sorted(designs)}"
        )
    d = designs[key]
    model = _model_for(study, d.controller, model_cache)
    topo = model.topology
    if d.topology != topo.name:
        raise VerificationError(
            f"design_point: design {key!r} was solved with topology {d.topology!r}, the study "
            f"TOML of {res.path} builds {topo.name!r}"
        )
    for what, stored, built in (
        ("dimension_names", tuple(d.dimension_names), topo.dimension_names),
        ("gain_names", tuple(d.gain_names), model.controller.gain_names),
    ):
        if stored != tuple(built):
            raise VerificationError(
                f"design_point: design {key!r} stores {what} {stored}, the rebuilt model has "
                f"{tuple(built)}"
            )
    c = d.contacts
    geometry = ContactGeometry(
        points=c.sample_point, normals=c.sample_normal, curvature=c.curvature
    )
    objects = res.objects
    obj = objects.get(d.scenario) if d.scenario else None
    if obj is None and not d.scenario and len(objects) == 1:
        obj = next(iter(objects.values()))
    if obj is not None:
        mass, inertia = float(obj.mass), float(obj.inertia)
        wrench, gravity = np.asarray(obj.wrench), np.asarray(obj.gravity)
    else:  # no object group: D = diag(m, m, I_B, D_g) and the study's loads
        loads = study.loads
        mass, inertia = float(d.D[0, 0]), float(d.D[2, 2])
        wrench = np.array([*loads.force, loads.moment])
        gravity = np.array(loads.gravity_vector)
    tau = np.asarray(d.tau_star, dtype=float)
    point = GraspPoint(
        q=d.q, dims=d.dims, gains=d.gains, geometry=geometry, slopes=c.c, mass=mass,
        inertia=inertia, tau_star=tau if np.all(np.isfinite(tau)) else None, wrench=wrench,
        gravity=gravity,
    )  # fmt: skip
    if check:
        _check_rebuilt(model, point, d, res.path)
    spec = _object_spec(study, d.scenario)
    shape = spec.build_shape() if spec is not None else None
    return model, point, shape


def design_point(results_file, design_id, *, study_dir=None, check: bool = True,
                 trust: bool | None = None):  # fmt: skip
    """Rebuild a stored design's model and grasp point from the results file alone.

    The model comes from the study TOML stored in the file (topology with its
    options, contact law, the design's controller structure); the point from
    ``/designs/<id>`` (``dims``, ``q``, ``gains``, ``tau_star``, and per
    contact the boundary sample the combination chose — ``sample_point``,
    ``sample_normal`` in the body frame — its ``curvature`` and the loading
    slope ``c``) and ``/object/<scenario>`` (mass, inertia, wrench, gravity;
    without that group: ``D``'s diagonal and the study's ``[loads]``).

    Parameters
    ----------
    results_file : str, Path or codesign.results.ResultsFile
        The file (an open one is not closed).
    design_id : str or int
        Group name under ``/designs``.
    study_dir : path-like, optional
        Directory the study's relative paths (a topology module, a contour CSV)
        are resolved against; default the current directory. The file does not
        record where the study file was.
    check : bool
        Linearise the rebuilt point and require ``D``, ``Kp``, ``Kd`` to match
        the stored ones to 1e-8 (relative) and the equilibrium residual to
        1e-8 of the largest contact force [N].
    trust : bool, optional
        See :func:`load_study`.

    Returns
    -------
    model : codesign.model.GraspModel
    point : codesign.model.GraspPoint
    shape : codesign.objects.Shape or None
        The object's shape (its own frame; the centroid is the body origin), or
        None when the study does not name the design's object.

    Raises
    ------
    codesign.errors.ResultsError
        No such design, an empty study TOML, or an untrusted study that would run code.
    codesign.errors.VerificationError
        A topology/controller/name mismatch, or a rebuilt linearisation that
        differs from the stored one.
    codesign.errors.StudyError
        The stored study TOML does not load (e.g. a relative path without
        ``study_dir``).
    """
    if isinstance(results_file, cres.ResultsFile):
        study = load_study(results_file, study_dir, trust=trust)
        return _design_point(results_file, design_id, study, None, check)
    with cres.open(results_file, warn=False) as res:
        return _design_point(res, design_id, load_study(res, study_dir, trust=trust), None, check)


def simulate_design(path, design_id: str, perturbation: float = 0.01, *,
                    t_end: float | None = None, trust: bool | None = None):  # fmt: skip
    """Simulate a stored design nonlinearly from the file alone.

    Parameters
    ----------
    path : str or Path
        The results file.
    design_id : str
        The design.
    perturbation : float
        Initial deviation, a fraction of the smallest overlap [-], in (0, 1).
    t_end : float, optional
        Simulated time [s], run whatever it costs. By default the horizon rule of
        :meth:`codesign.stability.Simulator.run`: 3 time constants ``1/σ`` of the
        slowest mode (and 3 of its periods), within the cost limit
        :data:`codesign.stability.MAX_CYCLES`. A run shorter than that rule needs
        has the verdict ``inconclusive``.
    trust : bool, optional
        See :func:`load_study`.

    Returns
    -------
    codesign.stability.SimulationResult

    Raises
    ------
    codesign.errors.ModelError
        A ``t_end`` or ``perturbation`` that is not a positive finite number.
    """
    with cres.open(path, warn=False) as f:
        model, point, _shape = design_point(f, design_id, trust=trust)
    return Simulator(model).run(point, perturbation=perturbation, t_end=t_end)
