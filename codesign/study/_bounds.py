"""Bounds on a study's size and plausible ranges of its physical values (private).

Two tables, both applied when a study is loaded (so ``codesign check`` reports
what ``codesign run`` would otherwise meet hours later):

**Work bounds** (errors). A run solves one co-design NLP per work unit —
(object, combination, dimension cell) — and keeps a row of the feasibility table
per unit; each design then gets its stability maps. The estimate is an upper
bound (before the pre-selection rejects combinations):

=====================  =============================================  =================
quantity               estimate                                       bound
=====================  =============================================  =================
NLP solves             objects × P(samples, k) × cells                :data:`MAX_SOLVES`
map points per design  resolution² × sections × frames                :data:`MAX_MAP_POINTS`
=====================  =============================================  =================

``P(N, k) = N!/(N - k)!`` counts the ordered pad assignments (Algorithm 6.1
tries each order). :data:`MAX_SOLVES` = 10⁶ solves take about
:data:`SOLVE_SECONDS` × 10⁶ ≈ 6 CPU-hours on the smallest topology (measured:
20 ms a solve for the two-pad fixture; larger topologies are slower) and about
:data:`UNIT_BYTES` per unit of feasibility table (≈ 0.3 GB in memory and in
the file for a two-joint gripper). :data:`MAX_MAP_POINTS` = 4·10⁶ grid points per
design take about 80 s at the mapper's 5·10⁴ points/s and 56 bytes a point
(≈ 0.2 GB) — and one map is at most :data:`MAX_RESOLUTION`² = 10⁶ points.
Single keys have integer ranges too (``search.samples`` ≤ 10⁵, ``cells`` ≤ 10⁴
per dimension, ``maps.resolution`` ≤ 1000, see the field docs), so no integer
reaches numpy's int64 limits.

**Plausible ranges** (warnings, one line each; the study still loads). Study
values are SI; a value outside the physical range of its unit is most likely
given in another unit (millimetres, MPa, g/cm³, degrees):

=============================  ========  =================  ========================
quantity (keys)                unit      plausible range    likely slip
=============================  ========  =================  ========================
object size (r, a, b,          m         [1e-4, 2]          millimetres
thickness, vertices, points)
position, gripper dimension,   m         \\|x\\| <= 2         millimetres
prismatic joint limit, pose
angle (pose θ, angular         rad       \\|x\\| <= 2π        degrees
dimension, revolute limit)
clearance                      m         <= 0.5             millimetres
shear modulus G                Pa        [1e3, 1e12]        MPa or GPa
density                        kg/m³     [10, 25000]        g/cm³
mass                           kg        [1e-5, 200]        grams
stiffness k_n, k_t, k_stick    N/m       [1, 1e10]          N/mm
friction coefficient μ         –         [0.01, 3]
contact force f_min, f_max     N         [1e-4, 1e5]        kN
damping b_n, b_t               N·s/m     <= 1e6
external force                 N         \\|F\\| <= 1e5
external moment                N·m       \\|M\\| <= 1e4       N·mm
gravitational acceleration g   m/s²      [0.1, 30]          cm/s² or ft/s²
actuator limit                 N·m, N    [1e-3, 1e5]        N·mm
time scale omega0              rad/s     [0.1, 1e6]
decay rate sigma_min           1/s       <= 1e4
=============================  ========  =================  ========================

The ranges span soft gels (G ≈ 1 kPa) to diamond, expanded foam to osmium,
a 0.1 mm fingertip to a 2 m whole-arm manipulator.

Import convention::

    import codesign as cds
    from codesign import study

    s = study.load("studies/whole_arm_ellipse.toml")
    print(s.warnings)       # () for a plausible study
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from codesign.study._checks import InvalidStudyKey, _show

__all__ = [
    "MAX_CELLS",
    "MAX_MAP_POINTS",
    "MAX_RESOLUTION",
    "MAX_SAMPLES",
    "MAX_SOLVES",
    "PLAUSIBLE_RANGES",
    "SOLVE_SECONDS",
    "UNIT_BYTES",
]

MAX_SOLVES = 1_000_000
"""Largest number of co-design NLP solves a study may ask for: objects × P(samples, k) × cells."""
MAX_MAP_POINTS = 4_000_000
"""Largest number of stability-map grid points per design: resolution² × sections × frames."""
MAX_RESOLUTION = 1000
"""Largest ``maps.resolution`` (and ``codesign map --res``): 10⁶ points per map."""
MAX_SAMPLES = 100_000
"""Largest ``search.samples``."""
MAX_CELLS = 10_000
"""Largest ``cells`` of one dimension."""
SOLVE_SECONDS = 0.02
"""CPU time of one co-design NLP solve used in the estimates [s] (measured on the fixture)."""
MAP_POINTS_PER_SECOND = 5.0e4
"""Stability-map throughput used in the estimates [points/s] (the mapper's target)."""
UNIT_BYTES = 300
"""Bytes of feasibility table per work unit used in the estimates (two joints, two pads)."""

_TWO_PI = 2.0 * math.pi

PLAUSIBLE_RANGES: dict[str, tuple[str, str, float | None, float, str]] = {
    # kind: (what, unit, lower (None: |x| <= upper), upper, likely slip)
    "size": ("an object size", "m", 1e-4, 2.0, "millimetres"),
    "position": ("a position or length", "m", None, 2.0, "millimetres"),
    "angle": ("an angle", "rad", None, _TWO_PI, "degrees"),
    "clearance": ("a clearance", "m", 0.0, 0.5, "millimetres"),
    "G": ("a shear modulus", "Pa", 1e3, 1e12, "MPa or GPa"),
    "density": ("a mass density", "kg/m³", 10.0, 25_000.0, "g/cm³"),
    "mass": ("a mass", "kg", 1e-5, 200.0, "grams"),
    "stiffness": ("a contact stiffness", "N/m", 1.0, 1e10, "N/mm"),
    "mu": ("a friction coefficient", "-", 0.01, 3.0, ""),
    "force": ("a contact force", "N", 1e-4, 1e5, "kN"),
    "damping": ("a damping coefficient", "N·s/m", 0.0, 1e6, ""),
    "load": ("an external force", "N", None, 1e5, ""),
    "moment": ("an external moment", "N·m", None, 1e4, "N·mm"),
    "g": ("a gravitational acceleration", "m/s²", 0.1, 30.0, "cm/s² or ft/s²"),
    "actuator": ("an actuator limit", "N·m or N", 1e-3, 1e5, "N·mm"),
    "omega0": ("a time scale", "rad/s", 0.1, 1e6, ""),
    "sigma": ("a decay rate", "1/s", 0.0, 1e4, ""),
}
"""The plausible range of each kind of value: what it is, its SI unit, bounds, likely slip."""


# ---------------------------------------------------------------------------
# work bounds
# ---------------------------------------------------------------------------


def _duration(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "more CPU-years than can be written"
    for unit, size in (("CPU-years", 3.15e7), ("CPU-days", 86400.0), ("CPU-hours", 3600.0),
                       ("CPU-minutes", 60.0)):  # fmt: skip
        if seconds >= size:
            return f"{seconds / size:.2g} {unit}"
    return f"{seconds:.2g} CPU-seconds"


def _count(n: int) -> str:
    """An exact count below 10⁹, else two significant digits."""
    if n < 1_000_000_000:
        return str(n)
    try:
        return f"{float(n):.2g}"
    except OverflowError:
        return f"about 10^{len(str(n)) - 1}"


def _size(n_bytes: float) -> str:
    if not math.isfinite(n_bytes):
        return "more bytes than can be written"
    for unit, size in (("TB", 1e12), ("GB", 1e9), ("MB", 1e6), ("kB", 1e3)):
        if n_bytes >= size:
            return f"{n_bytes / size:.2g} {unit}"
    return f"{n_bytes:.0f} bytes"


def _float(n: int) -> float:
    try:
        return float(n)
    except OverflowError:
        return math.inf


def check_work(study: Any) -> None:
    """Raise :class:`InvalidStudyKey` if the study asks for more work than the bounds allow.

    See the module docstring for the estimates and the bounds.
    """
    k, samples = study.search.k, study.search.samples
    n_objects, cells = len(study.objects), study.gripper.n_cells
    combos = math.perm(samples, k)
    solves = n_objects * combos * cells
    if solves > MAX_SOLVES:
        topo = study.gripper.model
        per_unit = 8 * (13 + len(study.gripper.dimensions) + 2 * topo.n_joints
                        + len(study.gain_names) + 4 * k) + 64  # fmt: skip
        work = _float(solves)
        what = (f"{n_objects} object{'s' * (n_objects != 1)} × {_count(combos)} combinations "
                f"(ordered {k}-tuples of {samples} samples) × {_count(cells)} "
                f"cell{'s' * (cells != 1)} = {_count(solves)} co-design NLP solves: about "
                f"{_duration(work * SOLVE_SECONDS)} at {SOLVE_SECONDS * 1e3:.0f} ms a solve and "
                f"{_size(work * per_unit)} of feasibility tables; the bound is {MAX_SOLVES:,} "
                f"solves (about {_duration(MAX_SOLVES * SOLVE_SECONDS)})")  # fmt: skip
        if n_objects * combos > MAX_SOLVES or cells == 1:
            raise InvalidStudyKey("search.samples", samples, f"{what}; lower search.samples")
        worst = max(study.gripper.dimensions, key=lambda d: d.cells)
        raise InvalidStudyKey(
            f"gripper.dimensions.{worst.name}.cells", worst.cells,
            f"{what}; lower the cells or search.samples",
        )  # fmt: skip
    maps = study.maps
    per_design = maps.resolution**2 * len(maps.sections) * len(maps.frames)
    if per_design > MAX_MAP_POINTS:
        raise InvalidStudyKey(
            "maps.resolution", maps.resolution,
            f"{maps.resolution}² points × {len(maps.sections)} sections × {len(maps.frames)} "
            f"frames = {_count(per_design)} map points per design: about "
            f"{_duration(per_design / MAP_POINTS_PER_SECOND)} and {_size(per_design * 56)} per "
            f"design; the bound is {MAX_MAP_POINTS:,} points per design — lower "
            "maps.resolution, the sections or the frames",
        )  # fmt: skip


# ---------------------------------------------------------------------------
# plausible ranges
# ---------------------------------------------------------------------------


def _flag(out: dict[str, str], key: str, value: Any, kind: str) -> None:
    """Add a warning for ``key`` if the number ``value`` lies outside the range of ``kind``."""
    if value is None or isinstance(value, bool):
        return
    x = float(value)
    if not math.isfinite(x):
        return
    what, unit, lower, upper, slip = PLAUSIBLE_RANGES[kind]
    if lower is None:
        ok, shown = abs(x) <= upper, f"|x| <= {upper:.4g}"
    else:
        ok, shown = lower <= x <= upper, f"[{lower:.4g}, {upper:.4g}]"
    if ok or key in out:
        return
    hint = f"; was it given in {slip}? (study values are SI)" if slip else ""
    out[key] = (f"{key} = {_show(value)}: {x:.4g} {unit} is outside the plausible range of "
                f"{what}, {shown} {unit}{hint}")  # fmt: skip


def plausibility(study: Any) -> tuple[str, ...]:
    """One message per value of ``study`` outside its plausible range (:data:`PLAUSIBLE_RANGES`)."""
    out: dict[str, str] = {}
    many = len(study.objects) > 1
    for i, o in enumerate(study.objects):
        k = f"object[{i}]" if many else "object"
        for name in ("r", "a", "b", "thickness"):
            _flag(out, f"{k}.{name}", getattr(o, name), "size")
        if o.corner_radius:
            _flag(out, f"{k}.corner_radius", o.corner_radius, "size")
        for name in ("vertices", "points"):
            pts = getattr(o, name)
            if pts:
                far = max((c for p in pts for c in p), key=abs)
                _flag(out, f"{k}.{name}", far, "position")
        _flag(out, f"{k}.pose[0]", o.pose[0], "position")
        _flag(out, f"{k}.pose[1]", o.pose[1], "position")
        _flag(out, f"{k}.pose[2]", o.pose[2], "angle")
        _flag(out, f"{k}.density", o.density, "density")
        _flag(out, f"{k}.mass", o.mass, "mass")
    c = study.contact
    _flag(out, "contact.G", c.G, "G")
    for name in ("k_n", "k_t", "k_stick"):
        _flag(out, f"contact.{name}", getattr(c, name), "stiffness")
    _flag(out, "contact.mu", c.mu, "mu")
    _flag(out, "contact.f_min", c.f_min, "force")
    _flag(out, "contact.f_max", c.f_max, "force")
    if c.damping == "linear":  # scaled damping has another unit [N·s/m²]
        _flag(out, "contact.b_n", c.b_n, "damping")
        _flag(out, "contact.b_t", c.b_t, "damping")
    g = study.gripper
    topo = g.model
    _flag(out, "gripper.clearance", g.clearance, "clearance")
    for d in g.dimensions:
        kind = "angle" if topo.dimension(d.name).unit == "rad" else "position"
        for part in ("upper", "lower", "nominal"):  # one warning per dimension
            before = len(out)
            _flag(out, f"gripper.dimensions.{d.name}.{part}", getattr(d, part), kind)
            if len(out) > before:
                break
    for i, joint in enumerate(topo.joints):
        kind = "angle" if joint.kind == "revolute" else "position"
        _flag(out, f"gripper.joint_lower[{i}]", g.joint_lower[i], kind)
        _flag(out, f"gripper.joint_upper[{i}]", g.joint_upper[i], kind)
        _flag(out, f"gripper.torque_limits[{i}]", g.torque_limits[i], "actuator")
    loads = study.loads
    _flag(out, "loads.force", math.hypot(*loads.force), "load")
    _flag(out, "loads.moment", loads.moment, "moment")
    if loads.gravity:
        _flag(out, "loads.g", loads.g, "g")
    _flag(out, "control.omega0", study.control.omega0, "omega0")
    _flag(out, "control.sigma_min", study.control.sigma_min, "sigma")
    return tuple(out.values())


def output_warnings(study: Any, cwd: str | os.PathLike | None = None) -> tuple[str, ...]:
    """A message for each ``[output]`` path that is absolute or leaves the working directory.

    Results are created exclusively (an existing file is never replaced), so a
    path elsewhere cannot overwrite anything; it is reported, not refused.
    """
    here = Path.cwd() if cwd is None else Path(cwd)
    out = []
    for name in ("path", "figures"):
        value = getattr(study.output, name)
        if value is None:
            continue
        target = (here / value).resolve()
        if Path(value).is_absolute() or not target.is_relative_to(here.resolve()):
            out.append(f"output.{name} = {_show(str(value))}: writes outside the working "
                       f"directory, to {target}")  # fmt: skip
    return tuple(out)
