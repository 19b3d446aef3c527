"""Shared numerics of the shapes: sample kinds, tolerances, Gauss–Legendre panels,
input validation, polygon helpers and the arc-length chain (private; re-exported
by :mod:`codesign.objects`).

Import convention::

    import codesign as cds
    from codesign.objects import Ellipse
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from codesign.errors import ModelError

__all__ = ["KINDS", "ExcludedSamplesWarning"]

KINDS = ("curved", "flat", "concave", "corner")
"""The sample kinds of a :class:`Boundary`."""

_FLAT_TOL = 1e-10  # |curvature| · perimeter at or below this is exactly flat
_CORNER_TOL = 1e-12  # arc distance to a sharp vertex (relative to the perimeter)
_GL_X, _GL_W = np.polynomial.legendre.leggauss(16)
_EPS = float(np.finfo(float).eps)


class ExcludedSamplesWarning(UserWarning):
    """Some samples of a boundary are concave or sharp corners and are no candidates."""


# ---------------------------------------------------------------- helpers -----


def _shaped(value, shape: tuple, owner: str, name: str, dtype=float) -> np.ndarray:
    arr = np.array(value, dtype=dtype)
    if arr.shape != shape:
        raise ModelError(f"{owner}: {name} must have shape {shape}, got {arr.shape}")
    arr.setflags(write=False)
    return arr


def _as_points(value, owner: str, name: str) -> np.ndarray:
    try:
        pts = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise ModelError(f"{owner}: {name} must be an (N, 2) array of numbers [m]") from None
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise ModelError(f"{owner}: {name} must have shape (N, 2) [m], got {pts.shape}")
    bad = ~np.all(np.isfinite(pts), axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ModelError(f"{owner}: {name}[{i}] is not finite, got {pts[i].tolist()}")
    if len(pts) > 1 and np.array_equal(pts[0], pts[-1]):
        pts = pts[:-1]  # a repeated closing point
    if len(pts) < 3:
        raise ModelError(f"{owner}: {name} needs at least 3 distinct points, got {len(pts)}")
    step = np.linalg.norm(np.roll(pts, -1, axis=0) - pts, axis=1)
    tiny = step <= 1e-12 * max(float(np.ptp(pts, axis=0).max()), 1e-300)
    if tiny.any():
        i = int(np.flatnonzero(tiny)[0])
        j = (i + 1) % len(pts)
        raise ModelError(
            f"{owner}: {name}[{i}] and {name}[{j}] are repeated consecutive points, "
            f"got {pts[i].tolist()}"
        )
    return pts


def _signed_area(pts: np.ndarray) -> float:
    x, y = pts[:, 0], pts[:, 1]
    return 0.5 * float(np.sum(x * np.roll(y, -1) - np.roll(x, -1) * y))


def _ccw(pts: np.ndarray, owner: str, name: str) -> np.ndarray:
    """Reject zero area and return the points counter-clockwise, first point kept."""
    area = _signed_area(pts)
    scale = float(np.ptp(pts, axis=0).max())
    if abs(area) <= 1e-12 * scale**2:
        raise ModelError(
            f"{owner}: {name} enclose zero area (collinear or degenerate), area = {area:.3g} [m^2]"
        )
    return pts if area > 0 else np.concatenate([pts[:1], pts[:0:-1]])


def _find_crossing(pts: np.ndarray) -> tuple[int, int] | None:
    """First pair of non-adjacent segments of a closed polyline that cross or touch."""
    m = len(pts)
    p0, p1 = pts, np.roll(pts, -1, axis=0)
    lo, hi = np.minimum(p0, p1), np.maximum(p0, p1)
    seg = np.linalg.norm(p1 - p0, axis=1)
    tol = 1e-12 * float(np.ptp(pts, axis=0).max())
    order = np.argsort(lo[:, 0], kind="stable")  # sweep along x
    ends = np.searchsorted(lo[order, 0], hi[order, 0] + tol, side="right")
    starts = np.arange(m) + 1
    counts = np.clip(ends - starts, 0, None)
    if counts.sum() == 0:
        return None
    ii = np.repeat(np.arange(m), counts)
    jj = starts[ii] + np.arange(counts.sum()) - np.repeat(np.cumsum(counts) - counts, counts)
    a, b = order[ii], order[jj]
    keep = (lo[a, 1] <= hi[b, 1] + tol) & (lo[b, 1] <= hi[a, 1] + tol)
    gap = np.abs(a - b)
    keep &= (gap != 1) & (gap != m - 1)
    a, b = a[keep], b[keep]
    if a.size == 0:
        return None

    def side(q0, q1, r, length):
        d = (q1[:, 0] - q0[:, 0]) * (r[:, 1] - q0[:, 1]) - (q1[:, 1] - q0[:, 1]) * (
            r[:, 0] - q0[:, 0]
        )
        return np.where(np.abs(d) <= tol * length, 0, np.sign(d))

    def inside(r, k):
        return np.all((r >= lo[k] - tol) & (r <= hi[k] + tol), axis=1)

    s1, s2 = side(p0[b], p1[b], p0[a], seg[b]), side(p0[b], p1[b], p1[a], seg[b])
    s3, s4 = side(p0[a], p1[a], p0[b], seg[a]), side(p0[a], p1[a], p1[b], seg[a])
    hit = (s1 * s2 < 0) & (s3 * s4 < 0)
    hit |= (s1 == 0) & inside(p0[a], b) | (s2 == 0) & inside(p1[a], b)
    hit |= (s3 == 0) & inside(p0[b], a) | (s4 == 0) & inside(p1[b], a)
    if not hit.any():
        return None
    k = int(np.flatnonzero(hit)[0])
    return int(min(a[k], b[k])), int(max(a[k], b[k]))


def _graded_edges(n_uniform: int, ratio: float = 0.3, levels: int = 26) -> np.ndarray:
    """Panel edges on [0, 1], uniform plus geometric grading towards both ends."""
    g = ratio ** np.arange(1, levels + 1)
    e = np.unique(np.concatenate([np.linspace(0.0, 1.0, n_uniform + 1), g, 1.0 - g]))
    return e[np.concatenate([[True], np.diff(e) > 1e-15])]


class _Chain:
    """Arc length, its inverse and area moments of a chain of smooth pieces.

    ``evaluate(piece, w) -> (r, dr)`` gives the points ``r`` (M, 2) [m] and
    ``dr = ∂r/∂w`` at a parameter ``w`` of piece ``piece``; panels ``[w0, w1]`` of
    the given pieces, in the order of travel, tile the chain.
    """

    def __init__(self, evaluate: Callable, piece, w0, w1):
        self.evaluate = evaluate
        self.piece = np.asarray(piece, dtype=int)
        self.w0, self.w1 = np.asarray(w0, dtype=float), np.asarray(w1, dtype=float)
        half = 0.5 * (self.w1 - self.w0)
        w = 0.5 * (self.w0 + self.w1)[:, None] + half[:, None] * _GL_X
        r, dr = evaluate(np.repeat(self.piece, len(_GL_X)), w.ravel())
        shape = w.shape
        weight = half[:, None] * _GL_W
        self.lengths = np.sum(weight * np.hypot(dr[:, 0], dr[:, 1]).reshape(shape), axis=1)
        self.cum = np.concatenate([[0.0], np.cumsum(self.lengths)])
        self.length = float(self.cum[-1])
        x, y = r[:, 0].reshape(shape), r[:, 1].reshape(shape)
        cross = weight * (x * dr[:, 1].reshape(shape) - y * dr[:, 0].reshape(shape))
        self.area = 0.5 * float(np.sum(cross))  # ½∮(x dy − y dx)
        self.first = np.array([np.sum(cross * x), np.sum(cross * y)]) / 3.0  # ∫∫(x, y) dA
        self.polar = 0.25 * float(np.sum(cross * (x * x + y * y)))  # ∫∫(x² + y²) dA

    def _partial(self, piece, a, w):
        nodes = 0.5 * (a + w)[:, None] + 0.5 * (w - a)[:, None] * _GL_X
        _, dr = self.evaluate(np.repeat(piece, len(_GL_X)), nodes.ravel())
        speed = np.hypot(dr[:, 0], dr[:, 1]).reshape(nodes.shape)
        return 0.5 * (w - a) * (speed @ _GL_W)

    def locate(self, sigma: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Piece and parameter of the points at arc lengths ``sigma`` [m] along the chain."""
        sigma = np.clip(sigma, 0.0, self.length)
        k = np.clip(np.searchsorted(self.cum, sigma, side="right") - 1, 0, len(self.lengths) - 1)
        piece, base, a, b = self.piece[k], self.cum[k], self.w0[k], self.w1[k]
        frac = np.clip((sigma - base) / self.lengths[k], 0.0, 1.0)
        w = a + frac * (b - a)
        tol = 8.0 * _EPS * self.length
        at_start, at_end = sigma - base <= tol, self.cum[k + 1] - sigma <= tol
        w = np.where(at_start, a, np.where(at_end, b, w))
        done = at_start | at_end
        lo, hi = a.copy(), b.copy()
        for _ in range(60):
            if done.all():
                break
            f = base + self._partial(piece, a, w) - sigma
            done |= np.abs(f) <= tol
            hi, lo = np.where(f > 0, w, hi), np.where(f < 0, w, lo)
            _, dr = self.evaluate(piece, w)
            speed = np.hypot(dr[:, 0], dr[:, 1])
            step = np.divide(f, speed, out=np.full_like(f, np.inf), where=speed > 0)
            nxt = w - step
            nxt = np.where((nxt > lo) & (nxt < hi), nxt, 0.5 * (lo + hi))
            done |= hi - lo <= 4.0 * _EPS * np.maximum(1.0, np.abs(w))
            w = np.where(done, w, nxt)
        return piece, w
