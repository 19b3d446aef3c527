"""Compiled NLP functions, cached on disk once per machine (private; used by
:class:`codesign.nlp.CodesignNLP` with ``NLPOptions(jit=True)``).

IPOPT spends about a third of a co-design solve in CasADi's evaluation of the
NLP's functions (objective, constraints, their gradient and Jacobian). Compiled C
evaluates them 1.2–1.4× faster per solve, with the same iterates, but compiling
one NLP takes half a minute (its C source is about 2 MB). So it is compiled
**once per machine**: the shared library is kept in the cache directory under
the SHA-256 of the NLP's serialised expression graph, the compiler command and
CasADi's version, and every later build of the same NLP structure — in any
worker, run or study — loads it (:func:`compiled_oracle`). Two processes that
need the same library at once compile it once (the second waits on a file lock).

The library holds the oracle ``nlp`` (``x, p -> f, g``) and the functions IPOPT
asks it for by name (``nlp_f``, ``nlp_g``, ``nlp_grad_f``, ``nlp_jac_g`` and
``nlp_grad``, for the multipliers of the parameters), so ``casadi.nlpsol`` built
on the loaded :func:`casadi.external` needs no derivative of its own.

The cache directory is ``$CODESIGN_CACHE_DIR`` if set, else
``$XDG_CACHE_HOME/codesign`` (``~/.cache/codesign``); the compiler is ``$CC`` if
set, else ``cc``.

Import convention::

    import codesign as cds
    oracle = cds.nlp._compiled.compiled_oracle(expressions, "codesign")
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import os
import shlex
import shutil
import subprocess
import tempfile
from pathlib import Path

import casadi as ca

from codesign.errors import ModelError

__all__ = ["COMPILE_FLAGS", "cache_dir", "compiled_oracle", "compiler", "nlp_function"]

COMPILE_FLAGS = ("-O1", "-fPIC", "-shared")
"""Flags of the compile: ``-O1`` measured best (higher levels compile far longer)."""

_DERIVED = (
    ("nlp_f", ("x", "p"), ("f",), {}),
    ("nlp_g", ("x", "p"), ("g",), {}),
    ("nlp_grad_f", ("x", "p"), ("f", "grad:f:x"), {}),
    ("nlp_jac_g", ("x", "p"), ("g", "jac:g:x"), {}),
    ("nlp_grad", ("x", "p", "lam:f", "lam:g"), ("f", "g", "grad:gamma:x", "grad:gamma:p"),
     {"gamma": ["f", "g"]}),
)  # fmt: skip
"""The functions IPOPT's interface asks its oracle for, by name (limited-memory Hessian)."""


def cache_dir() -> Path:
    """The directory of the compiled libraries (see the module notes)."""
    if os.environ.get("CODESIGN_CACHE_DIR"):
        return Path(os.environ["CODESIGN_CACHE_DIR"])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "codesign"


def compiler() -> list[str]:
    """The C compiler command (``$CC`` or ``cc``).

    Raises
    ------
    ModelError
        No such compiler is on the ``PATH``.
    """
    command = shlex.split(os.environ.get("CC") or "cc")
    if not command or shutil.which(command[0]) is None:
        raise ModelError(
            f"jit: no C compiler {command[0] if command else '(empty $CC)'!r} on the PATH; "
            "install one (e.g. gcc) or set [solver] jit = false"
        )
    return command


def nlp_function(expressions: dict) -> ca.Function:
    """The NLP ``{"x", "p", "f", "g"}`` as the Function ``nlp: (x, p) -> (f, g)``."""
    return ca.Function("nlp", [expressions["x"], expressions["p"]],
                       [expressions["f"], expressions["g"]], ["x", "p"], ["f", "g"])  # fmt: skip


def _source(oracle: ca.Function) -> str:
    """The C source of the oracle and its derived functions."""
    gen = ca.CodeGenerator("codesign_nlp.c", {"with_header": False})
    gen.add(oracle)
    for name, inputs, outputs, aux in _DERIVED:
        gen.add(oracle.factory(name, list(inputs), list(outputs), aux))
    return gen.dump()


@contextlib.contextmanager
def _locked(path: Path):
    """An exclusive lock on ``path`` (created if missing) while the block runs."""
    with open(path, "a") as handle:
        fcntl.flock(handle, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(handle, fcntl.LOCK_UN)


def compiled_oracle(expressions: dict, name: str) -> ca.Function:
    """The NLP ``{"x", "p", "f", "g"}`` (SX) as a compiled oracle, built once per machine.

    Parameters
    ----------
    expressions : dict
        The NLP's symbols and expressions, as given to ``casadi.nlpsol``.
    name : str
        A label for the error messages.

    Returns
    -------
    casadi.Function
        An external ``nlp: (x, p) -> (f, g)`` whose library also holds the
        derived functions ``casadi.nlpsol`` asks for.

    Raises
    ------
    ModelError
        No C compiler, an unwritable cache directory, or the compile failed (the
        message holds the compiler's output).
    """
    command = compiler()
    oracle = nlp_function(expressions)
    # the key: the serialised expression graph (cheap; the C source is generated only
    # to compile), what is derived from it, the compiler and CasADi's version
    key = [oracle.serialize(), repr(_DERIVED), *command, *COMPILE_FLAGS, ca.__version__]
    digest = hashlib.sha256("\0".join(key).encode()).hexdigest()[:32]
    folder = cache_dir()
    library = folder / f"nlp_{digest}.so"
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with _locked(folder / f"nlp_{digest}.lock"):
            if not library.exists():  # compile into a temporary file, then rename: atomic
                with tempfile.TemporaryDirectory(dir=folder) as tmp:
                    src, out = Path(tmp) / "codesign_nlp.c", Path(tmp) / "codesign_nlp.so"
                    src.write_text(_source(oracle))
                    run = subprocess.run([*command, *COMPILE_FLAGS, str(src), "-o", str(out)],
                                         capture_output=True, text=True)  # fmt: skip
                    if run.returncode != 0:
                        why = run.stderr.strip()[-2000:]
                        raise ModelError(f"jit: compiling the {name} NLP failed "
                                         f"({' '.join(command)}): {why}")  # fmt: skip
                    os.replace(out, library)
    except OSError as exc:
        raise ModelError(f"jit: cannot use the cache directory {folder}: {exc}") from exc
    return ca.external("nlp", str(library))
