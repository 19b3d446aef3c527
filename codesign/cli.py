"""Command line: ``codesign <verb> ...`` — parse the arguments and dispatch, nothing else.

Each verb is one ``_add_<verb>(subparsers)`` function that adds its subparser
(with ``parents=[common]`` for the shared options) and sets
``handler=<function(args) -> int>``; register it in :data:`VERBS`. The work
itself lives in the library (``codesign.study`` for ``check``).

Exit codes: :data:`EXIT_OK` (0) success, :data:`EXIT_INFEASIBLE` (1) a study
finished with no feasible design, :data:`EXIT_BAD_INPUT` (2) bad input — a
usage error, an invalid study (:class:`~codesign.errors.CodesignError`) or an
unreadable input file (:class:`OSError`), reported as one line on stderr,
never a traceback.

Import convention::

    import codesign as cds
    from codesign.cli import main

    main(["check", "studies/whole_arm_ellipse.toml"])   # -> 0
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable, Sequence
from pathlib import Path

from codesign import __version__, study
from codesign.errors import CodesignError

__all__ = ["EXIT_BAD_INPUT", "EXIT_INFEASIBLE", "EXIT_OK", "VERBS", "build_parser", "main"]

EXIT_OK = 0
"""Success."""
EXIT_INFEASIBLE = 1
"""The study finished and found no feasible design."""
EXIT_BAD_INPUT = 2
"""Bad input: usage error, invalid study file, unreadable input file."""


def _error(verb: str, exc: BaseException) -> None:
    """Print ``codesign <verb>: error: <message>`` as one line on stderr."""
    message = " ".join(str(exc).split()) or type(exc).__name__
    print(f"codesign {verb}: error: {message}", file=sys.stderr)


# ---- check ----


def _check(args: argparse.Namespace) -> int:
    """Validate each study file; one line per file, exit 2 if any is invalid."""
    status = EXIT_OK
    for path in args.studies:
        try:
            s = study.load(path)
        except (CodesignError, OSError) as exc:
            _error("check", exc)
            status = EXIT_BAD_INPUT
            continue
        if not args.quiet:
            print(f"ok: {path} ({s.summary()})")
    return status


def _add_check(subparsers: argparse._SubParsersAction, common: argparse.ArgumentParser) -> None:
    p = subparsers.add_parser(
        "check",
        parents=[common],
        help="validate study files",
        description="Validate study files (TOML) without running them: every table, key and "
        "value is checked, the topology is built and the solver options are tried. Prints "
        "one line per file; exits 2 if any file is invalid.",
    )
    p.add_argument("studies", nargs="+", type=Path, metavar="STUDY", help="study file (.toml)")
    p.set_defaults(handler=_check)


# ---- the parser ----

VERBS: tuple[Callable[[argparse._SubParsersAction, argparse.ArgumentParser], None], ...] = (
    _add_check,
)
"""The ``_add_<verb>`` functions, in the order ``--help`` lists them."""


def build_parser() -> argparse.ArgumentParser:
    """The ``codesign`` argument parser with every verb of :data:`VERBS`.

    Returns
    -------
    argparse.ArgumentParser
    """
    common = argparse.ArgumentParser(add_help=False)
    common.add_argument(
        "-q", "--quiet", action="store_true", help="print only errors (no progress, no summary)"
    )
    parser = argparse.ArgumentParser(
        prog="codesign",
        description="Co-design planar grippers and their PD grasp controllers.",
        epilog="Exit codes: 0 success, 1 no feasible design, 2 bad input.",
    )
    parser.add_argument("--version", action="version", version=f"codesign {__version__}")
    subparsers = parser.add_subparsers(dest="verb", metavar="VERB", required=True)
    for add in VERBS:
        add(subparsers, common)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the ``codesign`` command line.

    Parameters
    ----------
    argv : sequence of str, optional
        Arguments without the program name; default ``sys.argv[1:]``.

    Returns
    -------
    int
        The exit code: :data:`EXIT_OK`, :data:`EXIT_INFEASIBLE` or :data:`EXIT_BAD_INPUT`
        (``--help`` and ``--version`` return 0).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(None if argv is None else list(argv))
    except SystemExit as exc:  # --help, --version (0) or a usage error (2, already printed)
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    try:
        return args.handler(args)
    except (CodesignError, OSError) as exc:
        _error(args.verb, exc)
        return EXIT_BAD_INPUT
