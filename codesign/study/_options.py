"""The procedural study tables: control, loads, search, solver, maps, output (private).

Import convention::

    import codesign as cds
    from codesign.study import ControlSpec, SearchSpec, SolverSpec
"""

from __future__ import annotations

import functools
import json
import math
import os
import re
import signal
import subprocess
import sys
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from codesign._runtime.capture import captured
from codesign.model import CONTROLLER_STRUCTURES
from codesign.study._bounds import MAX_RESOLUTION, MAX_SAMPLES
from codesign.study._checks import (
    InvalidStudyKey,
    _boolean,
    _choice,
    _integer,
    _is_number,
    _kind,
    _nonnegative,
    _pairs,
    _positive,
    _real,
    _suggest,
    _text,
    _toml_key,
    _vector,
)

__all__ = [
    "SEARCH_MODES",
    "STABILITY_MODES",
    "ControlSpec",
    "LoadsSpec",
    "MapsSpec",
    "OutputSpec",
    "SearchSpec",
    "SolverSpec",
]

STABILITY_MODES = ("criterion", "exact")
"""Values of ``control.stability``: the sufficient criterion or a Lyapunov decay certificate."""
SEARCH_MODES = ("discrete", "continuous")
"""Values of ``search.mode``: sampled contact points, or points sliding along the boundary."""


@dataclass(frozen=True, kw_only=True)
class ControlSpec:
    """The PD grasp controller and the stability requirement: ``[control]``.

    Gain bounds apply to every structure (:data:`codesign.model.CONTROLLER_STRUCTURES`):
    ``kp_min ≤`` symmetric stiffness gains ``≤ kp_max``, ``|`` skew stiffness gains
    ``| ≤ kpas_max``, and likewise for damping. Units: [N·m/rad] and [N·m·s/rad]
    for revolute joints, [N/m] and [N·s/m] for prismatic ones.
    """

    structure: str = "scalar"
    """Gain structure: ``"scalar"`` (kps, kpas, kds, kdas), ``"diagonal"`` or ``"full"``."""
    stability: str = "criterion"
    """``"criterion"`` (certified by α β² − β γ δ − γ² > 0) or ``"exact"`` (Lyapunov decay)."""
    margin_min: float = 0.0
    """Criterion mode: required margin ``m >= margin_min`` [-], in [0, 1); values below
    :data:`codesign.nlp.MARGIN_FLOOR` (1e-6) are raised to it (the criterion is strict)."""
    sigma_min: float = 0.0
    """Exact mode: required decay rate ``σ >= sigma_min`` [1/s], >= 0."""
    kp_min: float = 0.0
    """Lower bound of the symmetric stiffness gains [N·m/rad or N/m], >= 0."""
    kp_max: float = 1.0e4
    """Upper bound of the symmetric stiffness gains [N·m/rad or N/m], finite, > kp_min."""
    kpas_max: float = 1.0e4
    """Bound of the magnitude of the skew stiffness gains [N·m/rad or N/m], finite, > 0."""
    kd_min: float = 0.0
    """Lower bound of the symmetric damping gains [N·m·s/rad or N·s/m], >= 0."""
    kd_max: float = 100.0
    """Upper bound of the symmetric damping gains [N·m·s/rad or N·s/m], finite, > kd_min."""
    kdas_max: float = 100.0
    """Bound of the magnitude of the skew damping gains [N·m·s/rad or N·s/m], finite, > 0."""
    omega0: float | None = None
    """Time scale of the non-dimensional stability constraints [rad/s], > 0; None = the NLP's
    default (:data:`codesign.nlp.DEFAULT_OMEGA0`, 900 rad/s)."""

    def __post_init__(self) -> None:
        k, put = "control", object.__setattr__
        _choice(f"{k}.structure", self.structure, CONTROLLER_STRUCTURES)
        _choice(f"{k}.stability", self.stability, STABILITY_MODES)
        rule = "criterion margin must be in [0, 1)"
        put(self, "margin_min", _real(f"{k}.margin_min", self.margin_min, "-", _unit, rule))
        put(self, "sigma_min", _nonnegative(f"{k}.sigma_min", self.sigma_min, "1/s"))
        for name, unit in (
            ("kp_max", "N·m/rad or N/m"),
            ("kpas_max", "N·m/rad or N/m"),
            ("kd_max", "N·m·s/rad or N·s/m"),
            ("kdas_max", "N·m·s/rad or N·s/m"),
        ):
            value = getattr(self, name)
            if _is_number(value) and math.isinf(value):
                raise InvalidStudyKey(
                    f"{k}.{name}", value, "gain bounds must be finite (unbounded gains run off)"
                )
            put(self, name, _positive(f"{k}.{name}", value, unit, "gain bound must"))
        for lo, hi, unit in (("kp_min", "kp_max", "N·m/rad"), ("kd_min", "kd_max", "N·m·s/rad")):
            put(self, lo, _nonnegative(f"{k}.{lo}", getattr(self, lo), unit))
            if getattr(self, lo) >= getattr(self, hi):
                raise InvalidStudyKey(
                    f"{k}.{lo}", getattr(self, lo), f"must be < {hi} = {getattr(self, hi)} [{unit}]"
                )
        if self.omega0 is not None:
            put(self, "omega0", _positive(f"{k}.omega0", self.omega0, "rad/s"))


def _unit(x: float) -> bool:
    return 0 <= x < 1


@dataclass(frozen=True, kw_only=True)
class LoadsSpec:
    """External loads on the object: ``[loads]``."""

    force: tuple[float, float] = (0.0, 0.0)
    """External force ``[Fx, Fy]`` on the object's centre of mass, world frame [N]."""
    moment: float = 0.0
    """External moment about the centre of mass [N·m], counter-clockwise positive."""
    gravity: bool = False
    """Apply gravity ``m g`` along ``gravity_direction`` (default off: a horizontal plane)."""
    gravity_direction: tuple[float, float] = (0.0, -1.0)
    """Direction of gravity in the world [-], nonzero; normalised to unit length on load."""
    g: float = 9.81
    """Gravitational acceleration [m/s²], > 0."""

    def __post_init__(self) -> None:
        k, put = "loads", object.__setattr__
        put(self, "force", _vector(f"{k}.force", self.force, 2, "N"))
        put(self, "moment", _real(f"{k}.moment", self.moment, "N·m"))
        put(self, "gravity", _boolean(f"{k}.gravity", self.gravity))
        d = _vector(f"{k}.gravity_direction", self.gravity_direction, 2, "-")
        norm = math.hypot(*d)
        if norm == 0:
            raise InvalidStudyKey(f"{k}.gravity_direction", self.gravity_direction, "is zero")
        if abs(norm - 1.0) > 4e-16:
            d = (d[0] / norm, d[1] / norm)
        put(self, "gravity_direction", d)
        put(self, "g", _positive(f"{k}.g", self.g, "m/s²"))

    @property
    def gravity_vector(self) -> tuple[float, float]:
        """Gravitational acceleration ``g·direction`` [m/s²], (0, 0) when gravity is off."""
        if not self.gravity:
            return (0.0, 0.0)
        return (self.g * self.gravity_direction[0], self.g * self.gravity_direction[1])


@dataclass(frozen=True, kw_only=True)
class SearchSpec:
    """The grasp search of Algorithms 6.1 / 6.2: ``[search]``."""

    samples: int = 64
    """Boundary samples N (candidate contact points), an integer in [3, 100000]; with the
    cells, objects × P(N, k) × cells co-design solves must stay within 10⁶ (see
    :data:`codesign.study.MAX_SOLVES`)."""
    k: int | None = None
    """Contacts per grasp, <= 64; must equal the topology's pad count (the default, filled in
    on load)."""
    preselect: bool = True
    """Reject combinations that cannot be in equilibrium within the friction cones first."""
    first_feasible: bool = False
    """Stop at the first feasible combination (Riedel et al.'s (2010) first-feasible mode)."""
    mode: str = "discrete"
    """``"discrete"`` (sampled points) or ``"continuous"`` (contact positions are NLP
    variables sliding along the boundary); used by ``codesign plan`` (Algorithm 6.2),
    Algorithm 6.1 always searches the samples."""
    multistart: int = 1
    """Continuous mode: how many of the best discrete grasps start a continuous search, in
    [1, 1000]."""
    max_combinations: int | None = None
    """Cap on the combinations tried, >= 1; None = all."""
    refine_per_object: int = 3
    """Algorithm 6.1's refinement: feasible combinations per object (best margins first) the
    refined gripper is to serve, each a stored design (with its maps), in [1, 100]."""
    seed: int = 0
    """Random seed in [0, 2³² − 1] (reserved: every search step is deterministic today)."""

    def __post_init__(self) -> None:
        k, put = "search", object.__setattr__
        put(self, "samples", _integer(f"{k}.samples", self.samples, 3, maximum=MAX_SAMPLES))
        if self.k is not None:
            put(self, "k", _integer(f"{k}.k", self.k, 1, maximum=64))
        put(self, "preselect", _boolean(f"{k}.preselect", self.preselect))
        put(self, "first_feasible", _boolean(f"{k}.first_feasible", self.first_feasible))
        _choice(f"{k}.mode", self.mode, SEARCH_MODES)
        put(self, "multistart", _integer(f"{k}.multistart", self.multistart, 1, maximum=1000))
        if self.max_combinations is not None:
            put(
                self,
                "max_combinations",
                _integer(f"{k}.max_combinations", self.max_combinations, 1),
            )
        refine = _integer(f"{k}.refine_per_object", self.refine_per_object, 1, maximum=100)
        put(self, "refine_per_object", refine)
        put(self, "seed", _integer(f"{k}.seed", self.seed, 0, maximum=2**32 - 1))


def _probe_nlpsol(options: dict[str, Any]) -> str | None:
    """Build a one-variable IPOPT solver with ``options``; the error text, or None if accepted."""
    import casadi as ca

    x = ca.SX.sym("x")
    with captured(descriptors=True) as printed:
        try:
            ca.nlpsol("study_check", "ipopt", {"x": x, "f": x**2}, options)
            return None
        except RuntimeError as exc:
            error = str(exc).strip().splitlines()[-1]
    error = re.sub(r"^.*?\.cpp:\d+: ", "", error)
    for line in printed.lines:  # IPOPT explains a bad setting on stdout
        if line.startswith("Setting: "):
            error = line.removeprefix("Setting: ").replace(" Check the option documentation.", "")
            ranges = [s.strip() for s in printed.lines if re.match(r"^\s*\S+ <=? \(.*\) <=? ", s)]
            error += f" (valid: {ranges[0]}, default in parentheses)" if ranges else ""
            break
    return error


_CASADI_KINDS = {  # CasADi option type: accepted Python types, wording
    "OT_BOOL": ((bool,), "true or false"),
    "OT_INT": ((int,), "an integer"),
    "OT_DOUBLE": ((int, float), "a number"),
    "OT_STRING": ((str,), "a string"),
}


def _check_solver_option(key: str, name: str, value: Any) -> None:
    import casadi as ca

    if isinstance(value, Mapping):
        raise InvalidStudyKey(
            key, value, 'nested tables are not allowed; quote dotted keys: "ipopt.max_iter" = 200'
        )
    if not isinstance(value, bool | int | float | str):
        raise InvalidStudyKey(
            key, value, f"must be a number, string or boolean, got {_kind(value)}"
        )
    if name.startswith("ipopt."):
        if isinstance(value, bool):
            raise InvalidStudyKey(key, value, 'IPOPT takes "yes"/"no" strings, not booleans')
        if isinstance(value, int) and not -(2**31) <= value < 2**31:
            raise InvalidStudyKey(key, value, "IPOPT's integer options are 32-bit: must be in "
                                  f"[{-(2**31)}, {2**31 - 1}]")  # fmt: skip
        if isinstance(value, float) and not math.isfinite(value):
            raise InvalidStudyKey(key, value, "must be finite (IPOPT writes infinity as 1e19 or "
                                  "larger)")  # fmt: skip
        error = _probe_nlpsol({name: value})
        if error:
            raise InvalidStudyKey(key, value, f"rejected by IPOPT: {error}")
        return
    try:
        kind = ca.nlpsol_option_type("ipopt", name)
    except RuntimeError:
        if _probe_nlpsol({f"ipopt.{name}": value}) is None:
            hint = f'; did you mean "ipopt.{name}"? (IPOPT options take the "ipopt." prefix)'
        else:
            known = [o for o in _COMMON_NLPSOL_OPTIONS if _has_nlpsol_option(o)]
            hint = _suggest(name, [*known, *ca.nlpsol_options("ipopt")])
        raise InvalidStudyKey(key, value, f"not a CasADi nlpsol option{hint}") from None
    if kind not in _CASADI_KINDS:
        raise InvalidStudyKey(key, value, f"CasADi option of type {kind} cannot be set here")
    kinds, wording = _CASADI_KINDS[kind]
    if isinstance(value, bool) != (bool in kinds) or not isinstance(value, kinds):
        raise InvalidStudyKey(key, value, f"CasADi option {name!r} takes {wording}")


_COMMON_NLPSOL_OPTIONS = (
    "print_time",
    "record_time",
    "expand",
    "error_on_fail",
    "verbose",
    "bound_consistency",
    "calc_lam_p",
    "calc_lam_x",
    "calc_f",
    "calc_g",
    "warn_initial_bounds",
    "ad_weight",
    "ad_weight_sp",
)


_LIBRARY_OPTIONS = ("linear_solver", "linear_system_scaling", "hsllib", "pardisolib",
                    "option_file_name")  # fmt: skip
"""IPOPT options that make it load a shared library (or read a file) when it solves: they are
tried by a solve in a child process, since a missing library can crash the solver."""

_SOLVE_MARK = "@@codesign-solver-probe@@"
_SOLVE_SCRIPT = f"""
import json, sys
import casadi as ca
options = json.loads(sys.argv[1])
options.update({{"ipopt.print_level": 5, "ipopt.sb": "yes", "print_time": False}})
options.pop("ipopt.output_file", None)
x = ca.SX.sym("x")
solver = ca.nlpsol("probe", "ipopt", {{"x": x, "f": (x - 1) ** 2, "g": x}}, options)
solver(x0=0, lbg=-10, ubg=10)
print("\\n{_SOLVE_MARK}" + json.dumps(solver.stats()["return_status"]), flush=True)
"""
_BROKEN_STATUSES = ("Invalid_Option", "Unrecoverable_Exception", "NonIpopt_Exception_Thrown",
                    "Insufficient_Memory", "Internal_Error")  # fmt: skip
SOLVE_PROBE_TIMEOUT = 120.0
"""Seconds the solver-options probe may take [s]."""


@functools.lru_cache(maxsize=32)
def _probe_solve(options_json: str) -> str:
    """Solve a one-variable NLP with the options in a child process; "" or what went wrong.

    IPOPT loads its linear solver (HSL's MA27…MA97, Pardiso, SPRAL) from a shared
    library when it first solves, not when the solver is built; a library that is
    absent makes the solve fail with ``Invalid_Option`` and can then crash the
    interpreter. A child process survives both and says which.
    """
    try:
        done = subprocess.run([sys.executable, "-c", _SOLVE_SCRIPT, options_json],
                              capture_output=True, text=True, timeout=SOLVE_PROBE_TIMEOUT,
                              check=False, stdin=subprocess.DEVNULL)  # fmt: skip
    except subprocess.TimeoutExpired:
        return (
            f"a one-variable solve with these options did not finish in {SOLVE_PROBE_TIMEOUT:g} s"
        )
    except OSError as exc:
        return f"cannot start a Python process to try the options: {exc}"
    printed = done.stdout + "\n" + done.stderr
    why = [line.split("Exception message:", 1)[1].strip() for line in printed.splitlines()
           if "Exception message:" in line]  # fmt: skip
    status = next((line[len(_SOLVE_MARK):].strip('" ') for line in done.stdout.splitlines()
                   if line.startswith(_SOLVE_MARK)), None)  # fmt: skip
    if status is not None and status not in _BROKEN_STATUSES and done.returncode == 0:
        return ""
    if why:
        return f"IPOPT cannot solve with this setting: {why[0]}"
    if status in _BROKEN_STATUSES:
        return f"a one-variable solve with them ends with IPOPT status {status}"
    if done.returncode < 0:
        try:
            name = signal.Signals(-done.returncode).name
        except ValueError:
            name = f"signal {-done.returncode}"
        return f"a one-variable solve with them crashed the solver ({name})"
    last = (done.stderr.strip().splitlines() or [""])[-1]
    return f"a one-variable solve with them failed (exit status {done.returncode}): {last[:200]}"


def _has_nlpsol_option(name: str) -> bool:
    import casadi as ca

    try:
        ca.nlpsol_option_type("ipopt", name)
    except RuntimeError:
        return False
    return True


@dataclass(frozen=True, kw_only=True)
class SolverSpec:
    """Solver options: ``[solver]``: the attempt policy, and options passed verbatim to
    ``casadi.nlpsol(..., "ipopt", options)``.

    The bare keys ``attempts``, ``retry_on``, ``screen``, ``screen_iter``,
    ``confirm_below``, ``confirm_iter``, ``screen_union``, ``stall_window``,
    ``stall_factor`` and ``extend_to`` set how each
    (combination, cell) pair is solved (:class:`codesign.nlp.SolvePolicy`; the
    fields below); ``jit`` compiles the NLPs (below). Every other key is an
    ``nlpsol`` option.

    Keys are CasADi ``nlpsol`` option names, so IPOPT's own options take the
    ``ipopt.`` prefix as a *quoted* key: ``"ipopt.max_iter" = 200``,
    ``"ipopt.tol" = 1e-8``; CasADi's are bare: ``print_time = false``. Values are
    numbers, strings or booleans (IPOPT's switches are ``"yes"``/``"no"``
    strings); nested tables are rejected. Each option is checked on load by
    building a one-variable IPOPT solver with it (IPOPT rejects unknown names and
    out-of-range values), and options that make IPOPT load a library
    (``"ipopt.linear_solver"``, ``linear_system_scaling``, ``hsllib``, ``pardisolib``,
    ``option_file_name``) by a one-variable solve in a child process: a linear solver this
    build of IPOPT cannot load (e.g. ``"ma97"`` without the HSL library) is an error here,
    not a crash of the run. Integer options must fit IPOPT's 32-bit integers. The
    runner's own defaults apply to keys not given here.
    """

    options: tuple[tuple[str, bool | int | float | str], ...] = ()
    """The options as ``(name, value)`` pairs, sorted by name."""
    attempts: tuple[int, ...] = (200, 100)
    """IPOPT iterations of each attempt at a (combination, cell) pair, 1 to 20 integers in
    [1, 100000] (a bare integer is one attempt); each attempt starts from the next-best pad
    placement. ``"ipopt.max_iter"``, when given, caps every attempt (and ``extend_to``).
    Default ``[200, 100]``."""
    retry_on: tuple[str, ...] = ("Maximum_Iterations_Exceeded", "Stalled")
    """Final statuses of an attempt that earn the next one (IPOPT's status names,
    ``"Stalled"``, ``"Verification_Failed"``)."""
    screen: bool = True
    """Solve the geometry NLP (no stability constraints, a relaxation) first and reject a
    pair it finds infeasible as ``Screen_Infeasible``."""
    screen_iter: int = 100
    """IPOPT iterations of the screen, in [1, 100000] (one that runs out is inconclusive)."""
    confirm_below: float = 0.03
    """A screen's local infeasibility is final only when its least constraint violation
    exceeds this, ≥ 0 [scaled constraint units]; a nearer rejection is decided by a full
    solve of ``confirm_iter`` iterations (:attr:`codesign.nlp.SolvePolicy.confirm_below`)."""
    confirm_iter: int = 60
    """IPOPT iterations of that deciding full solve, in [1, 100000] (extended while
    promising, like any attempt)."""
    screen_union: bool = False
    """Screen each combination once over the box of all the cells its pads reach before
    screening cell by cell: infeasible there, it is ``Screen_Infeasible`` in every cell.
    Opt-in: on the demo study at 48 samples, 20 % fewer iterations and the same design,
    but 1 of 242 feasible pairs lost (a local verdict from the first cell's start)."""
    stall_window: int = 60
    """Iterations in [0, 100000] over which the least constraint violation must fall to
    ``stall_factor`` of itself, else the attempt stops as ``Stalled``; 0 = never."""
    stall_factor: float = 0.9
    """The stall rule's required reduction, in (0, 1] [-]."""
    extend_to: int = 3000
    """An attempt still promising at its limit (constraint violation ≤ 1e-3, or halved over
    the last ``stall_window`` iterations) goes on up to this many iterations, in [0, 100000]
    (0 = never; :attr:`codesign.nlp.SolvePolicy.extend_to`). Going on changes no iterate, so
    the policy finds every pair the reference (one attempt of ``extend_to`` iterations, no
    screen, no stall rule) finds unless a solve stops being promising on the way (or the
    screen rejects the pair): measured on the demo study at 12, 16, 24, 32 and 48 samples
    and on every shipped synthesis study at its test size, none is lost
    (``python -m benchmarks policy --reference``)."""
    jit: bool = False
    """Evaluate the co-design NLPs as compiled C, compiled once per machine and NLP
    structure and cached on disk (``$CODESIGN_CACHE_DIR``, else ``~/.cache/codesign``;
    the compiler is ``$CC``, else ``cc``): the same iterates and results, 1.2–1.4x
    faster solves. The first run on a machine compiles the co-design NLP and its
    geometry screen (about a minute). Measured on the demo study, 2 workers: 48
    samples 63.5 -> 48.6 s, 16 samples 10.0 -> 9.8 s (its NLP stage is short)."""

    def __post_init__(self) -> None:
        options = _pairs("solver", self.options)
        for name in POLICY_KEYS:  # the attempt policy's keys, given in the same table
            if name in options:
                object.__setattr__(self, name, options.pop(name))
        self._check_policy()
        for name, value in options.items():
            _check_solver_option(f"solver.{_toml_key(name)}", name, value)
        loading = [n for n in options if n.removeprefix("ipopt.") in _LIBRARY_OPTIONS
                   and n.startswith("ipopt.")]  # fmt: skip
        if loading:
            error = _probe_solve(json.dumps(dict(sorted(options.items()))))
            if error:
                name = loading[0]
                hint = (" (IPOPT's default linear solver, mumps, needs no library)"
                        if name == "ipopt.linear_solver" else "")  # fmt: skip
                raise InvalidStudyKey(f"solver.{_toml_key(name)}", options[name], error + hint)
        object.__setattr__(self, "options", tuple(sorted(options.items())))

    def nlpsol_options(self) -> dict[str, bool | int | float | str]:
        """A fresh dict of the options, ready for ``casadi.nlpsol``."""
        return dict(self.options)

    def _check_policy(self) -> None:
        put = functools.partial(object.__setattr__, self)
        attempts = self.attempts
        if not isinstance(attempts, list | tuple):
            attempts = [attempts]
        if not 1 <= len(attempts) <= 20:
            raise InvalidStudyKey("solver.attempts", self.attempts, "must list 1 to 20 attempts")
        put("attempts", tuple(_integer(f"solver.attempts[{i}]", n, 1, maximum=100_000)
                              for i, n in enumerate(attempts)))  # fmt: skip
        retry = self.retry_on
        if not isinstance(retry, list | tuple):
            raise InvalidStudyKey("solver.retry_on", retry, "must be an array of status names")
        for i, name in enumerate(retry):
            _choice(f"solver.retry_on[{i}]", name, RETRY_STATUSES)
        put("retry_on", tuple(retry))
        put("screen", _boolean("solver.screen", self.screen))
        put("screen_iter", _integer("solver.screen_iter", self.screen_iter, 1, maximum=100_000))
        put("confirm_below", _nonnegative("solver.confirm_below", self.confirm_below, "-"))
        put("confirm_iter", _integer("solver.confirm_iter", self.confirm_iter, 1,
                                     maximum=100_000))  # fmt: skip
        put("screen_union", _boolean("solver.screen_union", self.screen_union))
        put("stall_window", _integer("solver.stall_window", self.stall_window, 0,
                                     maximum=100_000))  # fmt: skip
        put("stall_factor", _real("solver.stall_factor", self.stall_factor, "-",
                                  lambda x: 0 < x <= 1, "must be in (0, 1]"))  # fmt: skip
        put("extend_to", _integer("solver.extend_to", self.extend_to, 0, maximum=100_000))
        put("jit", _boolean("solver.jit", self.jit))
        if self.jit:  # a missing compiler is an error of the study, not of the run
            from codesign.errors import ModelError
            from codesign.nlp import jit_compiler

            try:
                jit_compiler()
            except ModelError as exc:
                raise InvalidStudyKey("solver.jit", True, str(exc)) from None


POLICY_KEYS = ("attempts", "retry_on", "screen", "screen_iter", "confirm_below", "confirm_iter",
               "screen_union", "stall_window", "stall_factor", "extend_to", "jit")  # fmt: skip
"""``[solver]`` keys of codesign's own — the attempt policy (:class:`codesign.nlp.SolvePolicy`)
and ``jit`` — not ``nlpsol``'s."""

RETRY_STATUSES = (
    "Maximum_Iterations_Exceeded", "Stalled", "Verification_Failed",
    "Infeasible_Problem_Detected", "Restoration_Failed", "Search_Direction_Becomes_Too_Small",
    "Diverging_Iterates", "Error_In_Step_Computation", "Invalid_Number_Detected",
    "Maximum_CpuTime_Exceeded", "Maximum_WallTime_Exceeded",
)  # fmt: skip
"""Statuses ``[solver] retry_on`` may name: IPOPT's failures, ``Stalled`` and
``Verification_Failed``."""


MAP_FRAMES = ("certified", "stable", "auto")
"""How a stored map frames its axes (``[maps] frames``)."""


@dataclass(frozen=True, kw_only=True)
class MapsSpec:
    """Stability-region maps: ``[maps]`` (2-D cross-sections of gain space through a design)."""

    sections: tuple[tuple[str, str], ...] | None = None
    """Gain pairs ``[["kpas", "kdas"], ...]`` (names of ``Controller.gain_names``); default
    ``(kpas, kdas), (kps, kds)`` for the scalar structure, the first stiffness/damping pair else."""
    resolution: int = 61
    """Grid points per axis, in [5, 1000]; resolution² × sections × frames must stay within
    4·10⁶ points per design (:data:`codesign.study.MAX_MAP_POINTS`)."""
    span: float | tuple[float, float] = 2.0
    """Half-range of an axis relative to the design's gain, ``g* (1 ± span)`` [-], > 0, where no
    region edge frames it (the fallback of the framing); one number, or ``[span0, span1]`` per
    axis."""
    frames: tuple[str, ...] = ("certified", "stable")
    """Maps stored per section: ``"certified"`` frames the region the criterion certifies (what
    the design guarantees; map ``<design>_<a>_<b>``), ``"stable"`` the wider exactly-stable
    region (``<design>_<a>_<b>_stable``), ``"auto"`` the plain ``g* (1 ± span)`` ranges
    (``<design>_<a>_<b>_auto``)."""
    full_grid: bool = False
    """Evaluate both measures at every grid point (True), or let the mapper refine only near
    the region boundaries (False)."""

    def __post_init__(self) -> None:
        k, put = "maps", object.__setattr__
        if self.sections is not None:
            v = self.sections
            if isinstance(v, str | Mapping) or not isinstance(v, list | tuple):
                raise InvalidStudyKey(f"{k}.sections", v, "must be an array of [gain, gain] pairs")
            out = []
            for i, pair in enumerate(v):
                key = f"{k}.sections[{i}]"
                if isinstance(pair, str) or not isinstance(pair, list | tuple) or len(pair) != 2:
                    raise InvalidStudyKey(key, pair, "must be a pair of gain names")
                a, b = (_text(f"{key}[{j}]", g, "a gain name") for j, g in enumerate(pair))
                if a == b:
                    raise InvalidStudyKey(key, pair, "needs two different gains")
                out.append((a, b))
            put(self, "sections", tuple(out))
        put(self, "resolution", _integer(f"{k}.resolution", self.resolution, 5,
                                           maximum=MAX_RESOLUTION))  # fmt: skip
        if isinstance(self.span, list | tuple):
            put(self, "span", _vector(f"{k}.span", self.span, 2, "-"))
            for i, v in enumerate(self.span):
                _positive(f"{k}.span[{i}]", v, "-")
        else:
            put(self, "span", _positive(f"{k}.span", self.span, "-"))
        frames = self.frames
        if isinstance(frames, str) or not isinstance(frames, list | tuple) or not frames:
            raise InvalidStudyKey(f"{k}.frames", frames,
                                  f"must be a non-empty array of {list(MAP_FRAMES)}")  # fmt: skip
        put(self, "frames", tuple(_choice(f"{k}.frames[{i}]", f, MAP_FRAMES)
                                  for i, f in enumerate(frames)))  # fmt: skip
        put(self, "full_grid", _boolean(f"{k}.full_grid", self.full_grid))


@dataclass(frozen=True, kw_only=True)
class OutputSpec:
    """Where results go: ``[output]``. Paths are relative to the current directory."""

    path: Path | None = None
    """HDF5 results file; default ``results/<study name>.h5``."""
    figures: Path | None = None
    """Folder for figures; default ``results/<study name>_figures``."""
    chunk_size: int = 16
    """Combinations per work unit (parallel task), in [1, 100000]."""

    def __post_init__(self) -> None:
        for name in ("path", "figures"):
            value = getattr(self, name)
            if value is not None:
                if not isinstance(value, str | os.PathLike) or not str(value):
                    raise InvalidStudyKey(f"output.{name}", value, "must be a non-empty path")
                object.__setattr__(self, name, Path(value))
        chunk = _integer("output.chunk_size", self.chunk_size, 1, maximum=100_000)
        object.__setattr__(self, "chunk_size", chunk)
