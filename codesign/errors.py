"""Error types of codesign.

Every error a user can cause is a :class:`ValueError` subclass, so callers that
only know the standard library can still catch it; the CLI maps
:class:`CodesignError` to exit code 2 with a one-line message.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

__all__ = [
    "CodesignError",
    "ModelError",
    "StudyError",
    "TopologyError",
    "VerificationError",
]


class CodesignError(Exception):
    """Base class of every error raised on purpose by codesign."""


class ModelError(CodesignError, ValueError):
    """Invalid physical description: a contact law, shape or grasp model."""


class TopologyError(CodesignError, ValueError):
    """Invalid gripper topology: bad dimension, joint, link or pad, or unknown name."""


class StudyError(CodesignError, ValueError):
    """Invalid study file; the message names the file, the key and the value."""


class VerificationError(CodesignError):
    """A solver's claim (feasible, stable) failed its independent numeric re-check."""
