"""Compare two results files dataset by dataset: ``python -m benchmarks.compare_results A B``.

Used to show that a refactoring leaves a study's results unchanged: every group,
dataset (values, dtype, shape) and attribute of ``A`` must be in ``B`` and equal,
and ``B`` may not add datasets except where ``--allow-new`` says. Things that
differ between any two runs are skipped: ``/timings``, wall times
(``solve_time``, ``wall_time``), and the root attributes ``created``,
``finished``, ``git_hash``, ``codesign_version``. Floats compare exactly unless ``--rtol`` is
given. Prints one line per difference and exits 1 if there is any.

Not a benchmark (no ``bench_`` prefix): ``make bench`` does not run it.
"""

from __future__ import annotations

import argparse
import sys

import h5py
import numpy as np

SKIP_GROUPS = ("timings",)
SKIP_NAMES = ("solve_time", "wall_time")
SKIP_ROOT_ATTRS = ("created", "finished", "git_hash", "codesign_version")
REFERENCE_ATTRS = ("DIMENSION_LIST", "REFERENCE_LIST")
"""Object references of dimension scales: file addresses, compared as scale names instead."""


def _equal(a, b, rtol: float) -> bool:
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape:
        return False
    if a.dtype.kind in "fc" and b.dtype.kind in "fc":
        return bool(np.allclose(a, b, rtol=rtol, atol=0.0, equal_nan=True))
    return bool(np.array_equal(a, b))


def compare(path_a, path_b, *, rtol: float = 0.0, ignore: tuple[str, ...] = ()) -> list[str]:
    """Differences between two results files, one string each (empty: equal).

    Parameters
    ----------
    path_a, path_b : path-like
    rtol : float
        Relative tolerance for floating-point values [-].
    ignore : tuple of str
        Dataset or attribute names (last path component) to skip as well.
    """
    out: list[str] = []
    skip = set(SKIP_NAMES) | set(ignore)
    with h5py.File(path_a, "r") as fa, h5py.File(path_b, "r") as fb:

        def attrs(name, oa, ob, root=False):
            for key in oa.attrs:
                if key in skip or key in REFERENCE_ATTRS or (root and key in SKIP_ROOT_ATTRS):
                    continue
                if key not in ob.attrs:
                    out.append(f"{name}: attribute {key!r} missing in B")
                elif not _equal(oa.attrs[key], ob.attrs[key], rtol):
                    out.append(f"{name}: attribute {key!r} differs")

        attrs("/", fa, fb, root=True)

        def visit(name, obj):
            parts = name.split("/")
            if parts[0] in SKIP_GROUPS or parts[-1] in skip:
                return
            if name not in fb:
                out.append(f"/{name}: missing in B")
                return
            other = fb[name]
            if isinstance(obj, h5py.Dataset):
                if not isinstance(other, h5py.Dataset):
                    out.append(f"/{name}: a dataset in A, a group in B")
                    return
                if obj.dtype.kind != other.dtype.kind:
                    out.append(f"/{name}: dtype {obj.dtype} vs {other.dtype}")
                elif not _equal(obj[()], other[()], rtol):
                    out.append(f"/{name}: values differ")
                scales = [[s.name.rsplit("/", 1)[-1] for s in d.values()] for d in obj.dims]
                if scales != [[s.name.rsplit("/", 1)[-1] for s in d.values()] for d in other.dims]:
                    out.append(f"/{name}: attached dimension scales differ")
            attrs(f"/{name}", obj, other)

        fa.visititems(visit)

        def extra(name, obj):
            parts = name.split("/")
            if parts[0] in SKIP_GROUPS or parts[-1] in skip:
                return
            if name not in fa:
                out.append(f"/{name}: only in B")

        fb.visititems(extra)
    return out


def main(argv: list[str] | None = None) -> int:
    """Compare two files; print the differences; 0 if equal, 1 if not."""
    parser = argparse.ArgumentParser(prog="python -m benchmarks.compare_results")
    parser.add_argument("a")
    parser.add_argument("b")
    parser.add_argument("--rtol", type=float, default=0.0)
    parser.add_argument("--ignore", default="", help="comma-separated names to skip as well")
    args = parser.parse_args(argv)
    ignore = tuple(n for n in args.ignore.split(",") if n)
    diffs = compare(args.a, args.b, rtol=args.rtol, ignore=ignore)
    for line in diffs:
        print(line)
    print(f"{len(diffs)} difference(s) between {args.a} and {args.b}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
