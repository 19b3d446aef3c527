"""Error types of codesign.

Every error raised on purpose is a :class:`CodesignError`; those a user can cause
with bad input are also :class:`ValueError` subclasses, so callers that only know
the standard library can still catch them. The CLI maps every
:class:`CodesignError` to exit code 2 with a one-line message; anything else
reaching it is an internal fault (exit 3, "please report").

Import convention::

    import codesign as cds
"""

from __future__ import annotations

__all__ = [
    "ArgumentError",
    "CodesignError",
    "ModelError",
    "ResultsError",
    "RunInterrupted",
    "StudyError",
    "TopologyError",
    "VerificationError",
]


class CodesignError(Exception):
    """Base class of every error raised on purpose by codesign."""


class ArgumentError(CodesignError, ValueError):
    """Invalid argument or option of a library call: workers, a scheduler address, a format."""


class ModelError(CodesignError, ValueError):
    """Invalid physical description: a contact law, shape or grasp model."""


class TopologyError(CodesignError, ValueError):
    """Invalid gripper topology: bad dimension, joint, link or pad, or unknown name."""


class ResultsError(CodesignError, ValueError):
    """Invalid results file or request on one: not a codesign file, no such design or map."""


class RunInterrupted(CodesignError):
    """A run stopped on a signal (SIGINT, SIGTERM); its results file is resumable.

    Attributes
    ----------
    signum : int
        The signal's number; the CLI exits with ``128 + signum`` (130, 143).
    """

    def __init__(self, message: str, signum: int):
        super().__init__(message)
        self.signum = int(signum)


class StudyError(CodesignError, ValueError):
    """Invalid study file; the message names the file, the key and the value."""


class VerificationError(CodesignError, ValueError):
    """A stored or computed claim failed its independent numeric re-check.

    Raised when a design rebuilt from a results file does not reproduce the
    stored ``D``, ``Kp``, ``Kd`` or equilibrium residual (the study TOML or
    codesign changed since the file was written).
    """
