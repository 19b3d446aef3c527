"""Command line: ``codesign <verb> ...`` — parse the arguments and dispatch, nothing else.

Each verb is one ``_add_<verb>(subparsers)`` function that adds its subparser
(with ``parents=[common]`` for the shared options) and sets
``handler=<function(args) -> int>``; register it in :data:`VERBS`. The work
itself lives in the application floor :mod:`codesign.app` (and
:mod:`codesign.study` for ``check``); the CLI talks to nothing else.

Exit codes: :data:`EXIT_OK` (0) success, :data:`EXIT_INFEASIBLE` (1) a study
finished with no feasible design, :data:`EXIT_BAD_INPUT` (2) bad input — a
usage error or a bad argument value (``--res 0``, ``--span -1``,
``--perturbation nan``), any error codesign raises on purpose
(:class:`~codesign.errors.CodesignError`: a bad study, argument or results
file), an unreadable input file (:class:`OSError`) or running out of memory —
reported as one line on stderr, never a traceback; :data:`EXIT_BROKEN_PIPE` (141,
silent) when the reader of stdout left (``codesign show FILE | head``); 128 + the signal's number
for a run stopped by a signal (130 Ctrl-C, 143 SIGTERM); :data:`EXIT_INTERNAL`
(3) an internal fault (a bug): one line asking to report it, and the traceback
with ``--debug``.

Every string that came from a file (a study, a results file) is printed through
:func:`codesign.app.show.printable`, so control characters reach the terminal
escaped (and long strings cut). Warnings — implausible study values, output paths
outside the working directory, a study that runs a topology module, and every
Python and CasADi warning (:func:`codesign.app.terminal.warning_channel`: numpy's
``RuntimeWarning``, excluded boundary samples, "NLP is overconstrained") — are one
line each on stderr, ``codesign <verb>: warning: ...``, also with ``--quiet``; ``--quiet`` silences
everything else but errors (progress, summaries, and what CasADi and IPOPT print
through Python's streams). The read verbs (``show``, ``plot``, ``map``,
``simulate``, ``report``, ``export``) never import code a results file names (a
topology module by path, or its source stored in the file) unless given
``--trust`` (:func:`codesign.app.stored.load_study`).

Import convention::

    import codesign as cds
    from codesign.cli import main

    main(["check", "studies/whole_arm_ellipse.toml"])   # -> 0
"""

from __future__ import annotations

import argparse
import contextlib
import math
import signal
import sys
import tomllib
from collections.abc import Callable, Iterator, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import codesign
from codesign._runtime.capture import captured
from codesign._runtime.signals import StopOnSignals, active, exit_at_last, stopping, until_exit
from codesign._util import counted
from codesign.errors import CodesignError, RunInterrupted

if TYPE_CHECKING:  # imported when a verb needs it: signals are handled from main's start
    from codesign import study

__all__ = ["EXIT_BAD_INPUT", "EXIT_BROKEN_PIPE", "EXIT_INFEASIBLE", "EXIT_INTERNAL",
           "EXIT_INTERRUPTED", "EXIT_OK", "VERBS", "build_parser", "main"]  # fmt: skip

EXIT_OK = 0
"""Success."""
EXIT_INFEASIBLE = 1
"""The study finished and found no feasible design."""
EXIT_BAD_INPUT = 2
"""Bad input: usage error, invalid study file or argument, unreadable or foreign input file."""
EXIT_INTERNAL = 3
"""An internal fault of codesign (a bug to report)."""
EXIT_INTERRUPTED = 130
"""Interrupted by the user (Ctrl-C); a signal ends a run with 128 + its number (SIGTERM: 143)."""
EXIT_BROKEN_PIPE = 141
"""The reader of stdout went away (``codesign show FILE | head``): 128 + SIGPIPE, no message."""

MAX_MAP_RESOLUTION = 1000
"""Largest ``map --res`` for a gain map: 10⁶ points (:data:`codesign.study.MAX_RESOLUTION`)."""
MAX_REGION_SAMPLES = 200
"""Largest ``map --axes s1,s2 --res``: N² = 40 000 grasp NLP solves (about 15 CPU-minutes)."""


def _printable(text: object) -> str:
    from codesign.app.show import printable

    return printable(text)


def _one_line(text: object) -> str:
    return _printable(" ".join(str(text).split()))


def _error(verb: str, exc: BaseException | str, stream=None) -> None:
    """Print ``codesign <verb>: error: <message>`` as one line on stderr (escaped)."""
    message = _one_line(exc) or type(exc).__name__
    print(f"codesign {verb}: error: {message}", file=sys.stderr if stream is None else stream)


def _warn(args: argparse.Namespace, message: str) -> None:
    """Print ``codesign <verb>: warning: <message>`` as one line on the real stderr."""
    stream = getattr(args, "stderr", None) or sys.stderr
    print(f"codesign {args.verb}: warning: {_one_line(message)}", file=stream)


class _Parser(argparse.ArgumentParser):
    """An ArgumentParser whose usage errors are one line: the error, then the usage."""

    def error(self, message: str):  # type: ignore[override]
        usage = " ".join(self.format_usage().split())
        self.exit(EXIT_BAD_INPUT, f"{self.prog}: error: {_one_line(message)}; {usage}\n")


# ---- typed arguments ----


def _bounded_int(low: int, high: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be an integer in [{low}, {high}], got {value}")
        return value

    parse.__name__ = "integer"
    return parse


def _fraction(text: str) -> float:
    """A finite number in (0, 1)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number in (0, 1), got {text!r}") from None
    if not (math.isfinite(value) and 0 < value < 1):
        raise argparse.ArgumentTypeError(f"must be a finite number in (0, 1), got {text!r}")
    return value


def _seconds(text: str) -> float:
    """A finite positive duration [s]."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds > 0, got {text!r}") from None
    if not (math.isfinite(value) and value > 0):
        raise argparse.ArgumentTypeError(f"must be a finite number of seconds > 0, got {text!r}")
    return value


def _name(text: str) -> str:
    """A design id: non-empty, without '/'."""
    if not text or "/" in text or text in (".", ".."):
        raise argparse.ArgumentTypeError(f"must be a design name without '/', got {text!r}")
    return text


# ---- study overrides (--set) ----


def _setting(text: str) -> tuple[str, object]:
    """``--set KEY=VALUE``: a dotted study key and a TOML value (bare words are strings)."""
    key, sep, value = text.partition("=")
    if not sep or not key.strip():
        raise argparse.ArgumentTypeError(f"must be KEY=VALUE, e.g. search.samples=8, got {text!r}")
    try:
        parsed = tomllib.loads(f"v = {value.strip()}")["v"]
    except tomllib.TOMLDecodeError:
        parsed = value.strip()
    return key.strip(), parsed


def _add_set(p: argparse.ArgumentParser) -> None:
    p.add_argument("--set", dest="overrides", action="append", type=_setting, default=[],
                   metavar="KEY=VALUE",
                   help="override a study value, e.g. --set search.samples=8, or one of a "
                   "named member of [[family]] or [[object]], e.g. --set family.ell.count=2 "
                   "(repeatable; the results file records the effective study)")  # fmt: skip


def _overrides(args: argparse.Namespace) -> dict:
    return dict(getattr(args, "overrides", None) or [])


def _load_study(path, overrides) -> study.Study:
    """:func:`codesign.study.load` (imported here: the library loads after the signal handlers)."""
    from codesign import study

    return study.load(path, overrides)


# ---- check ----


def _study_warnings(args: argparse.Namespace, s: study.Study, verb_runs: str) -> None:
    """The study's warnings on stderr, and a warning that it runs a topology module."""
    explicit_output = getattr(args, "output", None) is not None
    for message in s.warnings:
        if explicit_output and message.startswith("output.path"):
            continue
        _warn(args, f"{s.path}: {message}")
    module = s.topology_module
    if module is not None:
        _warn(args, f"{s.path}: gripper.topology is the Python module {str(module)!r}: "
              f"{verb_runs} it with your rights (run, plan and check all import it; check "
              "tries it in a child process first)")  # fmt: skip


def _check(args: argparse.Namespace) -> int:
    """Validate each study file; one line per file, exit 2 if any is invalid."""
    status = EXIT_OK
    for path in args.studies:
        try:
            s = _load_study(path, _overrides(args))
        except (CodesignError, OSError) as exc:
            _error("check", exc, args.stderr)
            status = EXIT_BAD_INPUT
            continue
        _study_warnings(args, s, "check ran")
        out = s.output.path
        if out is not None and Path(out).exists():
            _warn(args, f"{path}: the results file {str(Path(out).resolve())!r} exists; run "
                  "refuses to replace it (--resume continues it)")  # fmt: skip
        if not args.quiet:
            print(_printable(f"ok: {path} ({s.summary()})"))
    return status


def _add_check(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "check",
        parents=[common],
        help="validate study files",
        description="Validate study files (TOML) without running them: every table, key and "
        "value is checked, the work is bounded (combinations x cells, map points; the "
        "estimate in the message), the topology is built (a topology module runs in a child "
        "process first) and the solver options are tried (those loading a library by a "
        "solve in a child process). Prints one line per file; values outside their "
        "plausible physical range are warnings. Exits 2 if any file is invalid.",
    )
    p.add_argument("studies", nargs="+", type=Path, metavar="STUDY", help="study file (.toml)")
    _add_set(p)
    p.set_defaults(handler=_check)


# ---- run ----
def _run(args: argparse.Namespace) -> int:
    """Run a study (Algorithm 6.1) and write its HDF5 results file."""
    from codesign.app import run_study
    from codesign.app.progress import StageBars

    s = _load_study(args.study, _overrides(args))
    _study_warnings(args, s, "run runs")
    with StageBars(s.name, file=args.stderr) as bars:
        outcome = run_study(s, workers=args.workers, scheduler=args.scheduler,
                            resume=args.resume or args.force_resume,
                            force_resume=args.force_resume,
                            progress=None if args.quiet else bars, output=args.output)  # fmt: skip
    if not args.quiet:
        designs, pairs = counted(len(outcome.designs), "design"), counted(outcome.n_pairs, "pair")
        print(_printable(f"{Path(outcome.path).resolve()}: {designs} {', '.join(outcome.designs)}; "
                         f"{pairs} in {counted(outcome.n_units, 'work unit')}"
                         f" ({outcome.n_resumed} resumed) in {outcome.wall_time:.1f} s"
                         + (f"; {outcome.message}" if outcome.message else "")))  # fmt: skip
    return EXIT_OK if outcome.success else EXIT_INFEASIBLE


def _add_run(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "run", parents=[common], help="run a design study (Algorithm 6.1)",
        description="Run a study: combinations, force stage, the co-design NLP per "
        "(combination, dimension cell), intersection and refinement; writes the HDF5 "
        "results file chunk by chunk and marks it complete at the end.",
    )  # fmt: skip
    p.add_argument("study", type=Path, metavar="STUDY", help="study file (.toml)")
    _add_set(p)
    where = p.add_mutually_exclusive_group()
    where.add_argument("--workers", type=_bounded_int(1, 4096), default=None, metavar="N",
                       help="local worker processes (default: all cores; 1 = serial)")  # fmt: skip
    where.add_argument("--scheduler", default=None, metavar="ADDRESS",
                       help="Dask scheduler address, e.g. tcp://host:8786")  # fmt: skip
    p.add_argument("--resume", action="store_true",
                   help="continue a killed run from its results file")  # fmt: skip
    p.add_argument("--force-resume", action="store_true",
                   help="resume even though the study changed since the file was written "
                   "(recorded in the file)")  # fmt: skip
    p.add_argument("--output", type=Path, default=None, metavar="FILE",
                   help="results file (default: the study's [output] path)")  # fmt: skip
    p.set_defaults(handler=_run)


# ---- show ----
def _show(args: argparse.Namespace) -> int:
    from codesign.app import design_summary, summary

    print(design_summary(args.results, args.design) if args.design else summary(args.results))
    return EXIT_OK


def _add_trust(p: argparse.ArgumentParser) -> None:
    p.add_argument("--trust", action="store_true",
                   help="allow rebuilding a study that runs code named in the results file (a "
                   "topology module given by path, solver options loading libraries); without "
                   "it such a file is refused. Studies naming a built-in topology need no "
                   "trust")  # fmt: skip


def _add_show(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "show", parents=[common], help="summarise a results file",
        description="Summarise a results file: study, status, counts, best designs, timings; "
        "--design ID describes one design.",
    )  # fmt: skip
    p.add_argument("results", type=Path, metavar="RESULTS", help="results file (.h5)")
    p.add_argument("--design", type=_name, default=None, metavar="ID",
                   help="one design, e.g. design0")  # fmt: skip
    _add_trust(p)
    p.set_defaults(handler=_show)


# ---- plan ----
def _plan(args: argparse.Namespace) -> int:
    from codesign.app import plan_study

    s = _load_study(args.study, _overrides(args))
    _study_warnings(args, s, "plan runs")
    outcome = plan_study(s, output=args.output)
    if not args.quiet:
        print("\n".join(_printable(line) for line in str(outcome.text).splitlines()))
        grasps = counted(len(outcome.designs), "grasp")
        print(_printable(f"{Path(outcome.path).resolve()}: {grasps} stored in "
                         f"{outcome.wall_time:.1f} s"))  # fmt: skip
    return EXIT_OK if outcome.success else EXIT_INFEASIBLE


def _add_plan(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "plan", parents=[common], help="plan a grasp for a given gripper (Algorithm 6.2)",
        description="Plan the least-force stable grasp of each object for the study's "
        "gripper (its fixed dimensions; free ones, e.g. the base, are placed) and write a "
        "results file like run's (the grasps as designs, /plan per object).",
    )  # fmt: skip
    p.add_argument("study", type=Path, metavar="STUDY", help="study file (.toml)")
    _add_set(p)
    p.add_argument("--output", type=Path, default=None, metavar="FILE",
                   help="results file (default: the study's [output] path)")  # fmt: skip
    p.set_defaults(handler=_plan)


# ---- simulate ----
def _simulate(args: argparse.Namespace) -> int:
    from codesign.app import simulate_design, simulation_report

    sim = simulate_design(args.results, args.design, args.perturbation, t_end=args.t_end,
                          trust=args.trust)  # fmt: skip
    print(simulation_report(args.design, sim))
    return EXIT_OK


def _add_simulate(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "simulate", parents=[common], help="nonlinear simulation of a stored design",
        description="Rebuild a stored design from the results file and simulate the "
        "nonlinear grasp from a small perturbation (separation and slip included). By default "
        "the run lasts 3 time constants 1/sigma of the slowest mode (and 3 of its periods), "
        "within a cost limit; a run cut short is 'inconclusive'.",
    )  # fmt: skip
    p.add_argument("results", type=Path, metavar="RESULTS", help="results file (.h5)")
    p.add_argument("--design", type=_name, required=True, metavar="ID",
                   help="design id, e.g. design0")  # fmt: skip
    p.add_argument(
        "--perturbation", type=_fraction, default=0.01,
        help="initial deviation, fraction of the smallest overlap, in (0, 1) (default 0.01)",
    )  # fmt: skip
    p.add_argument("--t-end", type=_seconds, default=None, metavar="SECONDS",
                   help="simulated time [s], run whatever it costs (default: 3 time constants "
                   "of the slowest mode, within the cost limit); shorter than that needs: "
                   "verdict 'inconclusive'")  # fmt: skip
    _add_trust(p)
    p.set_defaults(handler=_simulate)


# ---- map ----
def _map(args: argparse.Namespace) -> int:
    from codesign.app import compute_map, compute_region_map

    axes = tuple(a.strip() for a in args.axes.split(","))
    if len(axes) != 2:
        raise CodesignError(f"--axes must name two gains separated by a comma, got {args.axes!r}")
    if axes == ("s1", "s2"):
        if args.colour is not None:
            raise CodesignError("--colour colours a gain map; the grasp-region map of --axes "
                                "s1,s2 has no margin or decay rate to colour")  # fmt: skip
        if args.res is not None and not 3 <= args.res <= MAX_REGION_SAMPLES:
            raise CodesignError(f"--res for --axes s1,s2 counts boundary samples (N² grasp "
                                f"solves): must be in [3, {MAX_REGION_SAMPLES}], got "
                                f"{args.res}")  # fmt: skip
        name = compute_region_map(args.results, args.design, samples=args.res,
                                  overwrite=args.replace,
                                  warn=lambda message: _warn(args, message))  # fmt: skip
        if not args.quiet:
            print(_printable(f"{args.results}: stored /regions/{name}"))
        return EXIT_OK
    name = compute_map(args.results, args.design, axes=axes,
                       resolution=61 if args.res is None else args.res, span=args.span,
                       frame=args.frame, overwrite=args.replace,
                       colour=args.colour or "region",
                       warn=lambda message: _warn(args, message))  # fmt: skip
    if not args.quiet:
        print(_printable(f"{args.results}: stored /maps/{name}"))
    return EXIT_OK


def _add_map(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "map", parents=[common], help="compute and store a stability map of a design",
        description="Compute a 2-D gain-space cross-section (criterion margin and exact "
        "decay rate) through a stored design and store it under /maps/<name>.",
    )  # fmt: skip
    p.add_argument("results", type=Path, metavar="RESULTS", help="results file (.h5)")
    p.add_argument("--design", type=_name, required=True, metavar="ID",
                   help="design id, e.g. design0")  # fmt: skip
    p.add_argument("--axes", default="kpas,kdas",
                   help="two gains, e.g. kpas,kdas; or s1,s2 for the grasp-region map of the "
                   "design's gripper over the two contact positions (Bloss, 1993)")  # fmt: skip
    p.add_argument("--res", type=_bounded_int(2, MAX_MAP_RESOLUTION), default=None,
                   metavar="N",
                   help=f"grid points per axis, 2 to {MAX_MAP_RESOLUTION} (default 61); for "
                   f"s1,s2 the boundary samples, 3 to {MAX_REGION_SAMPLES} (default: the "
                   "study's [search] samples)")  # fmt: skip
    p.add_argument("--frame", choices=("certified", "stable", "auto"), default="certified",
                   help="frame the axes on the certified region (what the design "
                   "guarantees), the wider exactly-stable region, or the plain spans")  # fmt: skip
    p.add_argument("--colour", choices=("region", "margin", "decay"), default=None,
                   help="what the map's figure (codesign plot) colours: the regions (default), "
                   "the criterion margin [-] or the exact decay rate [1/s]")  # fmt: skip
    p.add_argument("--span", type=_spans, default=2.0, metavar="S[,S]",
                   help="relative half-range of the axes where no region edge frames them, "
                   "one value or one per axis (default 2)")  # fmt: skip
    p.add_argument("--replace", action="store_true",
                   help="replace a stored map of the same name (a warning names it); "
                   "without it such a map is kept and the command exits 2")  # fmt: skip
    _add_trust(p)
    p.set_defaults(handler=_map)


def _spans(text: str) -> float | tuple[float, float]:
    """``--span``: one positive number or two separated by a comma."""
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number or two, got {text!r}") from None
    if len(values) not in (1, 2) or not all(v > 0 and v < float("inf") for v in values):
        raise argparse.ArgumentTypeError(f"must be one or two finite numbers > 0, got {text!r}")
    return values[0] if len(values) == 1 else values


# ---- plot ----
FIGURE_FORMATS = ("png", "pdf", "svg")
"""The image formats ``codesign plot --format`` writes."""


def _plot(args: argparse.Namespace) -> int:
    from codesign.app import write_figures

    out = (
        args.out
        if args.out is not None
        else args.results.with_suffix("").parent / (args.results.stem + "_figures")
    )
    files = write_figures(args.results, out, formats=tuple(args.formats or ("png", "pdf")))
    if not args.quiet:
        print(_printable(f"{len(files)} files in {Path(out).resolve()}"))
    return EXIT_OK


def _add_plot(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "plot", parents=[common], help="write the figures of a results file",
        description="Write figures (PNG and PDF unless --format says otherwise) for "
        "everything stored: stability maps, "
        "grasps, gain sweeps, coverage over the dimension cells, grasp regions.",
    )  # fmt: skip
    p.add_argument("results", type=Path, metavar="RESULTS", help="results file (.h5)")
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: RESULTS without .h5 + _figures)")  # fmt: skip
    p.add_argument("--format", dest="formats", action="append", choices=FIGURE_FORMATS,
                   metavar="FORMAT", help="an image format to write, one of "
                   f"{', '.join(FIGURE_FORMATS)} (repeatable; default png and pdf)")  # fmt: skip
    _add_trust(p)
    p.set_defaults(handler=_plot)


# ---- report ----
def _report(args: argparse.Namespace) -> int:
    from codesign.app.report import write_report

    page = write_report(args.results, args.out)
    if not args.quiet:
        print(_printable(Path(page).resolve()))
    return EXIT_OK


def _add_report(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "report", parents=[common], help="write a self-contained HTML report of a results file",
        description="Write one HTML page that opens offline: the study, the designs with "
        "units, the verification of each design rebuilt from the file, feasibility "
        "statistics, the maps and figures (embedded) and the timings.",
    )  # fmt: skip
    p.add_argument("results", type=Path, metavar="RESULTS", help="results file (.h5)")
    p.add_argument("--out", type=Path, default=None, metavar="FILE",
                   help="the page (default: RESULTS without .h5 + _report.html)")  # fmt: skip
    _add_trust(p)
    p.set_defaults(handler=_report)


# ---- export ----
def _export(args: argparse.Namespace) -> int:
    from codesign.app.export import export_linear, export_tables

    if args.csv is None and args.linear is None:
        raise CodesignError("give --csv DIR (the tables) or --linear FILE --design ID "
                            "(a design's linear model), or both")  # fmt: skip
    if args.linear is not None and args.design is None:
        raise CodesignError("--linear FILE needs --design ID (e.g. --design design0)")
    files = [] if args.csv is None else list(export_tables(args.results, args.csv))
    if args.linear is not None:
        files.append(export_linear(args.results, args.design, args.linear))
    if not args.quiet:
        print("\n".join(_printable(f) for f in files))
    return EXIT_OK


def _add_export(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "export", parents=[common], help="write a results file's tables as CSV, or a design's "
        "linear model (.npz, .mat)",
        description="Write the feasibility table(s) (one row per object, combination and "
        "cell) and the designs (one row each) as CSV files, units in the headers; and/or one "
        "design's linearised dynamics for python-control or MATLAB: M, Kp, Kd, the "
        "closed-loop A, the open-loop A_open and B (joint torques in) and the PD gain K "
        "(A = A_open - B K), with names and units.",
    )  # fmt: skip
    p.add_argument("results", type=Path, metavar="RESULTS", help="results file (.h5)")
    p.add_argument("--csv", type=Path, default=None, metavar="DIR", help="output folder")
    p.add_argument("--linear", type=Path, default=None, metavar="FILE",
                   help="write the design's linear model to FILE.npz (numpy) or FILE.mat "
                   "(MATLAB); needs --design")  # fmt: skip
    p.add_argument("--design", type=_name, default=None, metavar="ID",
                   help="the design of --linear, e.g. design0")  # fmt: skip
    _add_trust(p)
    p.set_defaults(handler=_export)


# ---- thresholds ----
def _thresholds(args: argparse.Namespace) -> int:
    from codesign.app.thresholds import study_threshold_curves, write_threshold_outputs

    s = _load_study(args.study, _overrides(args))
    _study_warnings(args, s, "thresholds runs")
    out = args.out if args.out is not None else Path("results") / f"{s.name}_thresholds"
    curves = study_threshold_curves(s)
    table, files = write_threshold_outputs(curves, out, s.name)
    if not args.quiet:
        print(table)
        print(_printable(f"{len(files)} files in {Path(out).resolve()}"))
    return EXIT_OK


def _add_thresholds(
    subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser
) -> None:
    p = subparsers.add_parser(
        "thresholds", parents=[common],
        help="stability thresholds in the force angle (the natural-compliance paper's trapezoid)",
        description="For a two-contact fixture study of a trapezoid (the natural-compliance "
        "paper's example): the force angle at which the criterion stops certifying and at "
        "which the exact eigenvalues lose stability, over the unknown aspect ratio and "
        "contact height; writes a CSV table and the curves (PNG, PDF).",
    )  # fmt: skip
    p.add_argument("study", type=Path, metavar="STUDY", help="study file (.toml)")
    _add_set(p)
    p.add_argument("--out", type=Path, default=None, metavar="DIR",
                   help="output folder (default: results/<study>_thresholds)")  # fmt: skip
    p.set_defaults(handler=_thresholds)


# ---- studies, init ----
def _studies(args: argparse.Namespace) -> int:
    from codesign.app.studies import listing

    print("\n".join(_printable(line) for line in listing().splitlines()))
    return EXIT_OK


def _add_studies(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "studies", parents=[common], help="list the studies and topologies shipped with codesign",
        description="List the study files and gripper topologies that come with codesign, "
        "one line each; codesign init NAME copies one into the current folder.",
    )  # fmt: skip
    p.set_defaults(handler=_studies)


def _init(args: argparse.Namespace) -> int:
    from codesign.app.studies import init

    path = init(args.name, args.out, force=args.force)
    if not args.quiet:
        print(_printable(f"wrote {path}"))
    return EXIT_OK


def _add_init(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "init", parents=[common], help="copy a shipped study (or topology) to edit and run",
        description="Copy a shipped study to NAME.toml (a topology module to NAME.py) in the "
        "current folder, to edit and run: codesign init whole_arm_ellipse; codesign run "
        "whole_arm_ellipse.toml. Refuses to replace an existing file unless --force.",
    )  # fmt: skip
    p.add_argument("name", metavar="NAME", help="a name that codesign studies lists")
    p.add_argument("--out", type=Path, default=None, metavar="PATH",
                   help="file to write, or an existing folder (default: the current "
                   "folder)")  # fmt: skip
    p.add_argument("--force", action="store_true", help="replace an existing file")
    p.set_defaults(handler=_init)


# ---- the parser ----

VERBS: tuple[Callable[[argparse._SubParsersAction, argparse.ArgumentParser], None], ...] = (
    _add_run,
    _add_show,
    _add_plan,
    _add_simulate,
    _add_map,
    _add_plot,
    _add_export,
    _add_report,
    _add_thresholds,
    _add_check,
    _add_studies,
    _add_init,
)
"""The ``_add_<verb>`` functions, in the order ``--help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """The ``codesign`` argument parser with every verb of :data:`VERBS`.

    Returns
    -------
    argparse.ArgumentParser
    """
    common = _Parser(add_help=False)
    common.add_argument(
        "-q", "--quiet", action="store_true",
        help="print only errors and warnings (no progress, no summary, no solver output)",
    )  # fmt: skip
    common.add_argument("--debug", action="store_true", default=argparse.SUPPRESS,
                        help="on an internal error, print the traceback")  # fmt: skip
    parser = _Parser(
        prog="codesign",
        description="Co-design planar grippers and their PD grasp controllers.",
        epilog="Exit codes: 0 success, 1 no feasible design, 2 bad input, 3 internal error "
        "(a bug), 130 interrupted (128 + signal), 141 stdout closed (| head).",
    )
    parser.add_argument("--version", action="version", version=f"codesign {codesign.__version__}")
    parser.add_argument("--debug", action="store_true",
                        help="on an internal error, print the traceback (any verb)")  # fmt: skip
    subparsers = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    for add in VERBS:
        add(subparsers, common)
    return parser


@contextlib.contextmanager
def _silenced(quiet: bool) -> Iterator[None]:
    """With ``quiet``, send what Python code prints (CasADi's and IPOPT's too) nowhere."""
    if not quiet:
        yield
        return
    with captured():
        yield


WRITING_VERBS = ("run", "plan", "map")
"""Verbs that write results files: SIGINT and SIGTERM stop them at a safe point
(:mod:`codesign._runtime.signals`), from :func:`main`'s start on; the other verbs keep the
default handlers (Ctrl-C interrupts them at once)."""

_REBUILDING_VERBS = ("simulate", "map", "plot", "report")
"""Read verbs that rebuild designs from the stored study: untrusted code is refused first."""


def _verb(args: argparse.Namespace) -> int:
    """Run the verb's handler (read verbs with ``--trust`` as given, default off)."""
    if not hasattr(args, "trust"):
        return args.handler(args)
    from codesign.app.stored import check_trust, trusting

    with trusting(args.trust):
        if args.verb in _REBUILDING_VERBS:
            check_trust(args.results)
        return args.handler(args)


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``codesign`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code: :data:`EXIT_OK`, :data:`EXIT_INFEASIBLE`, :data:`EXIT_BAD_INPUT`,
        :data:`EXIT_INTERNAL`, :data:`EXIT_INTERRUPTED` or 128 + a signal's number
        (``--help`` and ``--version`` return 0).

    Notes
    -----
    SIGINT and SIGTERM are handled from the first line on (:mod:`codesign._runtime.signals`):
    for :data:`WRITING_VERBS` a signal is a stop at the verb's next safe point (one
    line, 128 + signal, the file untouched or resumable); the other verbs get the
    default handlers back once the arguments are parsed. With ``argv`` None (the
    process's own command line) the handlers stay until it returns, and then the
    signals are ignored while the interpreter exits.
    """
    process = argv is None  # the process's own command line (the console script, -m codesign)
    if process:
        until_exit()  # the last exit hook: reports a signal that comes after the return
        if active() is None:
            StopOnSignals().__enter__()  # kept until the process exits
    with stopping("codesign") as stop:  # first thing: a signal from here on is a clean stop
        code = _parse_and_dispatch(argv, stop)
    if process:  # done and reported: from here a signal is held until the last exit hook,
        late = stop.signum  # which reports it (one line, 128 + signal) and ends the process
        if late is not None and code != 128 + late:  # after the verb's last check
            print(f"codesign: {signal.Signals(late).name} came as the command ended; its work "
                  "is done and what it wrote is complete", file=sys.stderr)  # fmt: skip
            code = 128 + late
        exit_at_last(code)
    return code


def _parse_and_dispatch(argv: Sequence[str] | None, stop: StopOnSignals) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:  # --help, --version (0) or a usage error (2, already printed)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    stop.verb = args.verb
    if args.verb not in WRITING_VERBS:  # nothing to keep safe: Ctrl-C interrupts at once
        stop.uninstall()
    return _dispatch(args, stop)


def _drop_stdout() -> None:
    """Point stdout at /dev/null: the interpreter's final flush must not fail on the pipe."""
    import os

    with contextlib.suppress(OSError, ValueError, AttributeError):
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())


def _dispatch(args: argparse.Namespace, stop: StopOnSignals) -> int:
    """Run the verb and map what it raised to an exit code and one line on stderr."""
    err = sys.stderr
    args.stderr = err
    try:
        stop.hint = "nothing was written"
        stop.check()  # a signal while starting up
        stop.hint = ""
        from codesign.app.terminal import warning_channel

        with _silenced(args.quiet), warning_channel(lambda message: _warn(args, message)):
            code = _verb(args)
        if stop.signum is not None:  # after the verb's last safe point: its work is done
            stop.hint = "it came after the work was done; what was written is complete"
            stop.check()
        return code
    except RunInterrupted as exc:
        _error(args.verb, exc, err)
        return 128 + exc.signum
    except BrokenPipeError:  # the reader of stdout left (codesign show FILE | head): quietly
        _drop_stdout()
        return EXIT_BROKEN_PIPE
    except (CodesignError, OSError) as exc:
        _error(args.verb, exc, err)
        return EXIT_BAD_INPUT
    except MemoryError:
        _error(args.verb, "out of memory: the request is too large for this machine (a "
               "study's work is bounded by codesign check; lower the sizes)", err)  # fmt: skip
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"codesign {args.verb}: interrupted", file=err)
        return EXIT_INTERRUPTED
    except (Exception, SystemExit) as exc:  # an internal fault: say it is a bug
        if args.debug:
            import traceback

            traceback.print_exception(exc, file=err)
        message = _one_line(f"{type(exc).__name__}: {exc}")
        hint = (
            "the traceback above" if args.debug else "the output of the same command with --debug"
        )
        print(f"codesign {args.verb}: internal error ({message}); this is a bug in codesign, "
              f"please report it with {hint}", file=err)  # fmt: skip
        return EXIT_INTERNAL
