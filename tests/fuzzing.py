"""Mutations of study files and results files for the fuzz tests and ``python -m benchmarks fuzz``.

Every mutation is drawn from a :class:`random.Random` (hypothesis supplies a seeded
one in the tests, the benchmark its own), so a failing case is replayed from its
seed. :func:`mutated_study` edits a parsed study — a leaf set to a hostile value
(numbers past a double, NaN, strings with control characters or of 20 000
characters, arrays nested 40 deep, dates, tables), a key deleted or added, a
table replaced by a scalar — and writes it as TOML, or damages the text itself
(cut, bytes inserted). :func:`mutate_results` edits a copy of a results file with
h5py: attributes, datasets of another kind or shape, datasets declaring gigabytes,
members deleted or added, bytes of the file flipped or cut. :func:`outcome` runs a
verb in-process and classifies what a user would see.

Import convention::

    from fuzzing import mutated_study, mutate_results, outcome
"""

from __future__ import annotations

import contextlib
import datetime
import io
import json
import math
import random
import re
import tomllib
from pathlib import Path
from typing import Any

import h5py
import numpy as np

__all__ = ["Outcome", "mutate_results", "mutated_study", "outcome", "toml_text"]

_STRINGS = [
    "",
    "x",
    "..",
    ".",
    "../../etc/x",
    "a/b",
    "a\x1b[31mred\x1b[0m",
    "line\nbreak",
    "bell\x07",
    "\u202eevil",
    "zero\u200bwidth",
    "nul\x00byte",
    "é" * 50,
    "s" * 20_000,
    "parallel_jaw",
    "fixture",
    "absent.py",
    "hertz-walton",
    "criterion",
    "exact",
    "ma97",
]


def _number(rng: random.Random) -> Any:
    return rng.choice([
        0, 1, -1, 2, 3, 7, 8, 10**9, 2**63 - 1, 2**63, 10**400, -(10**400), -5,
        0.0, -0.0, 0.5, 1e-3, 1e-300, 5e-324, 1e15, 1e16, 1e300, -1e300, math.inf, -math.inf,
        math.nan, 0.04, 850.0, 1e6,
    ])  # fmt: skip


def _value(rng: random.Random, depth: int = 0) -> Any:
    kind = rng.randrange(9 if depth < 3 else 5)
    if kind in (0, 1):
        return _number(rng)
    if kind == 2:
        return rng.choice(_STRINGS)
    if kind == 3:
        return rng.choice([True, False])
    if kind == 4:
        return rng.choice([datetime.date(2026, 1, 1), datetime.time(12, 0)])
    if kind == 5:
        n = rng.choice([40, 3, 1])
        nested: Any = [rng.random()]
        for _ in range(n):
            nested = [nested]
        return nested
    if kind == 6:
        return [_value(rng, depth + 1) for _ in range(rng.randrange(4))]
    if kind == 7:
        return [[_number(rng), _number(rng)] for _ in range(rng.randrange(5))]
    return {rng.choice(["a", "r", "lower", "cells", "x y", "ü"]): _value(rng, depth + 1)
            for _ in range(rng.randrange(3))}  # fmt: skip


def _paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            out.append((*prefix, k))
            out += _paths(v, (*prefix, k))
    elif isinstance(node, list):
        for i, v in enumerate(node):
            out.append((*prefix, i))
            out += _paths(v, (*prefix, i))
    return out


def _parent(data: Any, path: tuple) -> Any:
    for p in path[:-1]:
        data = data[p]
    return data


def mutated_study(text: str, rng: random.Random, edits: int | None = None) -> str:
    """A study TOML text with 1 to 4 hostile edits of ``text`` (or its text damaged).

    Parameters
    ----------
    text : str
        A valid study.
    rng : random.Random
    edits : int, optional
        Number of structural edits (default 1 to 4).

    Returns
    -------
    str
    """
    if rng.random() < 0.1:  # the text itself: cut, or bytes inserted
        at = rng.randrange(len(text))
        if rng.random() < 0.5:
            return text[:at]
        return text[:at] + rng.choice(["\x00", "[[", "]", '"', "=", "\x1b", "\ufeff"]) + text[at:]
    data = tomllib.loads(text)
    for _ in range(rng.randint(1, 4) if edits is None else edits):
        paths = _paths(data)
        op = rng.randrange(5)
        if op <= 1 and paths:  # a value replaced
            path = rng.choice(paths)
            _parent(data, path)[path[-1]] = _value(rng)
        elif op == 2 and paths:  # a key deleted
            path = rng.choice(paths)
            parent = _parent(data, path)
            if isinstance(parent, dict):
                del parent[path[-1]]
        elif op == 3:  # a key added to some table
            tables = [p for p in paths if isinstance(_parent(data, (*p, 0)), dict)] + [()]
            where = rng.choice(tables)
            node = data
            for p in where:
                node = node[p]
            if isinstance(node, dict):
                node[rng.choice(["extra", "samples", "r", "workers", "name", "seed"])] = _value(rng)
        else:  # a known key of the shipped studies set anywhere
            table = rng.choice(["object", "contact", "gripper", "search", "maps", "output",
                                "control", "loads", "solver"])  # fmt: skip
            node = data.setdefault(table, {})
            if isinstance(node, dict):
                key = rng.choice(["samples", "cells", "r", "a", "G", "mu", "pose", "name", "path",
                                  "resolution", "chunk_size", "topology", "shape", "k",
                                  '"ipopt.max_iter"', "margin_min", "kp_max"])  # fmt: skip
                node[key.strip('"')] = _value(rng)
    return toml_text(data)


def _key(k: str) -> str:
    return k if re.fullmatch(r"[A-Za-z0-9_-]+", k) else json.dumps(k)


def _literal(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v).replace("\\u0000", "\\u0000")
    if isinstance(v, datetime.date | datetime.time):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_literal(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{" + ", ".join(f"{_key(k)} = {_literal(x)}" for k, x in v.items()) + "}"
    raise TypeError(type(v))


def toml_text(data: dict) -> str:
    """``data`` as TOML: top-level scalars, then one ``[table]`` per table (inline below)."""
    lines = [f"{_key(k)} = {_literal(v)}" for k, v in data.items() if not isinstance(v, dict)]
    for k, v in data.items():
        if isinstance(v, dict):
            lines += ["", f"[{_key(k)}]"]
            lines += [f"{_key(a)} = {_literal(b)}" for a, b in v.items()]
    return "\n".join(lines) + "\n"


# ---- results files ----


def _members(f: h5py.File) -> tuple[list[str], list[str]]:
    groups, datasets = ["/"], []
    f.visititems(lambda n, o: (groups if isinstance(o, h5py.Group) else datasets).append(n))
    return groups, datasets


def _data(rng: random.Random) -> Any:
    kind = rng.randrange(7)
    shape = tuple(rng.choice([0, 1, 2, 3, 5, 56]) for _ in range(rng.randrange(4)))
    if kind == 0:
        return np.full(shape, rng.choice([np.nan, np.inf, -1.0, 0.0, 1e308]))
    if kind == 1:
        return np.zeros(shape, dtype=np.int64) + rng.choice([0, -1, 2**62, 7])
    if kind == 2:
        return np.zeros(shape, dtype=bool)
    if kind == 3:
        return np.array(rng.choice(_STRINGS[:13]), dtype=h5py.string_dtype())
    if kind == 4:
        return np.zeros(shape, dtype=complex)
    if kind == 5:
        return np.array([rng.choice(_STRINGS[:13]) for _ in range(3)], dtype=h5py.string_dtype())
    return rng.choice([1.0, -1, 0, "text"])


def _attribute(rng: random.Random) -> Any:
    return rng.choice([
        "", "complete", "running", "interrupted", "1.3", "2.0", "1.x", 7, -1.5, math.nan,
        "evil\x1b[2J" + "N" * rng.choice([10, 100_000]), np.arange(3.0),
        np.array(["a", "b"], dtype=h5py.string_dtype()), "[object]\nname = 1\n",
    ])  # fmt: skip


def mutate_results(path: Path, rng: random.Random, edits: int | None = None) -> None:
    """Apply 1 to 3 hostile edits to the results file ``path`` in place."""
    if rng.random() < 0.08:  # the bytes: cut, or some flipped
        raw = bytearray(path.read_bytes())
        if rng.random() < 0.5:
            path.write_bytes(bytes(raw[: rng.randrange(len(raw))]))
        else:
            for _ in range(rng.randint(1, 20)):
                raw[rng.randrange(len(raw))] ^= 1 << rng.randrange(8)
            path.write_bytes(bytes(raw))
        return
    with h5py.File(path, "r+") as f:
        for _ in range(rng.randint(1, 3) if edits is None else edits):
            groups, datasets = _members(f)
            op = rng.randrange(6)
            if op == 0:  # an attribute set
                obj = f[rng.choice(groups + datasets)]
                keys = list(obj.attrs) or ["units"]
                key = rng.choice([*keys, "status", "format_version", "study_toml", "study_name"])
                with contextlib.suppress(TypeError, ValueError, OSError, KeyError):
                    obj.attrs[key] = _attribute(rng)
            elif op == 1 and datasets:  # a dataset of another kind or shape
                name = rng.choice(datasets)
                with contextlib.suppress(TypeError, ValueError, OSError, KeyError):
                    del f[name]
                    f[name] = _data(rng)
            elif op == 2 and datasets:  # a dataset declaring gigabytes (no data written)
                name = rng.choice(datasets)
                with contextlib.suppress(TypeError, ValueError, OSError, KeyError):
                    old = f[name]
                    shape = (*(old.shape or (1,))[:-1], rng.choice([10**6, 10**8, 10**9]))
                    del f[name]
                    f.create_dataset(name, shape=shape, dtype="f8",
                                     chunks=(1,) * (len(shape) - 1) + (65536,))  # fmt: skip
            elif op == 3:  # a member deleted
                name = rng.choice(groups[1:] + datasets) if len(groups) > 1 else None
                if name is not None:
                    with contextlib.suppress(KeyError, OSError):
                        del f[name]
            elif op == 4:  # an attribute deleted
                obj = f[rng.choice(groups + datasets)]
                if obj.attrs:
                    with contextlib.suppress(KeyError, OSError):
                        del obj.attrs[rng.choice(list(obj.attrs))]
            else:  # a member added
                parent = f[rng.choice(groups)]
                with contextlib.suppress(TypeError, ValueError, OSError):
                    parent[rng.choice(["extra", "design9", "t", "margin", "x"])] = _data(rng)


# ---- outcomes ----


class Outcome:
    """What a user saw: the exit code and stdout/stderr, with the verdict on them."""

    def __init__(self, code: int, out: str, err: str, verb: str):
        self.code, self.out, self.err, self.verb = code, out, err, verb

    @property
    def problems(self) -> list[str]:
        """What is wrong: exit 3 or another code, a traceback, a stray or second error line."""
        found = []
        if self.code not in (0, 1, 2):
            found.append(f"exit {self.code}")
        if "Traceback" in self.out + self.err:
            found.append("a traceback")
        lines = self.err.splitlines()
        stray = [line for line in lines if not line.startswith(f"codesign {self.verb}: ")]
        if stray:
            found.append(f"stray stderr line {stray[0][:200]!r}")
        if sum(": error: " in line for line in lines) > 1:
            found.append("more than one error line")
        if self.code == 2 and not any(": error: " in line for line in lines):
            found.append("exit 2 without an error line")
        if "\x1b" in self.out + self.err:
            found.append("a raw ESC byte")
        return found


def outcome(argv: list[str]) -> Outcome:
    """Run ``codesign argv`` in this process and return what it printed and exited with."""
    from codesign.cli import main

    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        code = main(argv)
    return Outcome(code, out.getvalue(), err.getvalue(), argv[0])
