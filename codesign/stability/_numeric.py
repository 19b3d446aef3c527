"""Numeric helpers of the stability checks: input handling, rounding bounds and
batch threading (private; shared by the modules of :mod:`codesign.stability`).

Import convention::

    from codesign.stability._numeric import _scalar_or_array, _systems, _threaded
"""

from __future__ import annotations

import concurrent.futures
import math
import os
from itertools import pairwise
from typing import Any

import numpy as np

from codesign.errors import ModelError

__all__: list[str] = []  # helpers only; the checks are in _criterion, _eigen and _lyapunov

_SYMMETRY_RTOL = 1e-10
"""Relative asymmetry of ``D`` tolerated as rounding [-]."""


# ---------------------------------------------------------------------------
# numeric input handling
# ---------------------------------------------------------------------------


def _matrix_stack(owner: str, name: str, value: Any) -> np.ndarray:
    """Convert ``value`` to a float array of stacked square matrices ``(..., n, n)``."""
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{owner}: {name} must be a real array, got {value!r}") from exc
    if arr.ndim < 2 or arr.shape[-1] != arr.shape[-2] or arr.shape[-1] == 0:
        raise ModelError(
            f"{owner}: {name} must have shape (..., n, n) with n >= 1, got shape {arr.shape}"
        )
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"{owner}: {name} must be finite, got non-finite entries")
    return arr


def _systems(
    owner: str, D: Any, Kp: Any, Kd: Any
) -> tuple[np.ndarray, np.ndarray, np.ndarray, tuple[int, ...]]:
    """Validate ``(D, Kp, Kd)`` and return them with their broadcast batch shape."""
    D = _matrix_stack(owner, "D", D)
    Kp = _matrix_stack(owner, "Kp", Kp)
    Kd = _matrix_stack(owner, "Kd", Kd)
    n = D.shape[-1]
    for name, arr in (("Kp", Kp), ("Kd", Kd)):
        if arr.shape[-1] != n:
            raise ModelError(
                f"{owner}: {name} must be {n}x{n} like D, got shape {arr.shape} (D: {D.shape})"
            )
    try:
        batch = np.broadcast_shapes(D.shape[:-2], Kp.shape[:-2], Kd.shape[:-2])
    except ValueError as exc:
        raise ModelError(
            f"{owner}: leading axes of D {D.shape}, Kp {Kp.shape}, Kd {Kd.shape} do not broadcast"
        ) from exc
    return D, Kp, Kd, batch


def _cholesky(owner: str, D: np.ndarray) -> np.ndarray:
    """Batched lower Cholesky factor of ``D``; ``ModelError`` unless every ``D`` is SPD."""
    scale = np.max(np.abs(D), axis=(-2, -1))
    asym = np.max(np.abs(D - np.swapaxes(D, -1, -2)), axis=(-2, -1))
    bad = asym > _SYMMETRY_RTOL * scale
    if np.any(bad):
        index = tuple(int(i) for i in np.argwhere(bad)[0]) if bad.ndim else ()
        raise ModelError(
            f"{owner}: D must be symmetric, got |D - D^T| = {float(asym[index]):.3g} "
            f"at batch index {index} (max |D| = {float(scale[index]):.3g})"
        )
    try:
        return np.linalg.cholesky(D)
    except np.linalg.LinAlgError:
        lam = np.linalg.eigvalsh(D)[..., 0]
        index = tuple(int(i) for i in np.argwhere(lam <= 0)[0]) if lam.ndim else ()
        raise ModelError(
            f"{owner}: D must be positive definite, got smallest eigenvalue "
            f"{float(lam[index]):.6g} at batch index {index}"
        ) from None


def _inverse_factor(owner: str, D: np.ndarray) -> np.ndarray:
    """Batched ``L⁻¹`` of the Cholesky factor ``D = L Lᵀ``, by forward substitution.

    The loops run over the matrix order ``n``, never over systems; each step is
    a broadcast product on contiguous batch-last ``(n, n, ...)`` arrays. Products
    with ``L⁻¹`` are then batched ``matmul`` calls.
    """
    L = np.ascontiguousarray(np.moveaxis(_cholesky(owner, D), (-2, -1), (0, 1)))
    n = L.shape[0]
    rows: list[np.ndarray] = []
    for i in range(n):
        row = np.zeros((n, *L.shape[2:]))
        row[i] = 1.0
        for k in range(i):
            row = row - L[i, k][None] * rows[k]
        rows.append(row / L[i, i][None])
    return np.moveaxis(np.stack(rows), (0, 1), (-2, -1))


def _sym(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X + np.swapaxes(X, -1, -2))


def _skew(X: np.ndarray) -> np.ndarray:
    return 0.5 * (X - np.swapaxes(X, -1, -2))


def _scalar_or_array(x: np.ndarray) -> Any:
    """A 0-d result as a Python scalar, otherwise the array itself."""
    if np.ndim(x) == 0:
        return x.item()
    return x


# ---------------------------------------------------------------------------
# rounding bounds
# ---------------------------------------------------------------------------

_U = float(np.finfo(float).eps) / 2.0
"""Unit roundoff ``u = 2⁻⁵³`` of IEEE double precision [-]."""

_PHI_MAX = 0.5
"""Largest ``‖L̂⁻¹ D L̂⁻ᵀ − I‖`` for which the normalisation is trusted [-]."""


def _product_bound(k: int) -> float:
    """Constant ``c`` with ``|fl(XYZ) − XYZ| ≤ c·|X||Y||Z|`` for inner size ``k``.

    Each of the two products has ``|fl(XY) − XY| ≤ γ_k |X||Y|``,
    ``γ_k = ku/(1 − ku)`` (Higham, *Accuracy and Stability of Numerical
    Algorithms*, 2nd ed., §3.5), together ``γ_{2k}``; one more ``u`` covers the
    rounded symmetric/skew split of the middle factor (or an added term). The
    factor 2 over ``(2k + 2)u`` absorbs ``γ``'s denominator and the rounding of
    the bound's own evaluation (``|X|``, its products, the Frobenius norm).
    """
    return 2.0 * (2 * k + 2) * _U


def _eig_bound(k: int) -> float:
    """Backward error ``p(k)·u`` assumed of LAPACK's symmetric eigensolver and SVD.

    Both are backward stable: the computed eigen/singular values are exact for a
    matrix within ``p(k)·u·‖X‖₂`` of the input. LAPACK states ``p`` as "a modestly
    growing function"; ``p(k) = 4k²`` is above the a-priori bound of Householder
    tridiagonalisation/bidiagonalisation, which grows like ``k²`` at worst.
    """
    return 4.0 * k * k * _U


def _fro(X: np.ndarray) -> np.ndarray:
    """Batched Frobenius norm over the last two axes (an upper bound of ``‖X‖₂``)."""
    if np.iscomplexobj(X):
        X = np.abs(X)
    return np.sqrt(np.sum(X * X, axis=(-2, -1)))


def _finite_or_inf(x: np.ndarray) -> np.ndarray:
    """``x`` with every non-finite entry replaced by ``+inf`` (an unusable bound)."""
    return np.where(np.isfinite(x), x, np.inf)


def _normaliser(owner: str, D: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``T = L̂⁻¹`` (computed) and a rigorous bound ``φ ≥ ‖T D Tᵀ − I‖₂``.

    ``T`` is whatever float matrix the substitution returns; ``φ`` is measured a
    posteriori, so neither the Cholesky factor nor its inverse need be accurate:
    ``φ = ‖fl(T D Tᵀ) − I‖_F + c·‖|T||D||T|ᵀ‖_F`` with ``c`` of
    :func:`_product_bound`.
    """
    T = _inverse_factor(owner, D)
    TT = np.swapaxes(T, -1, -2)
    absT = np.abs(T)
    n = D.shape[-1]
    spread = absT @ np.abs(D) @ np.swapaxes(absT, -1, -2)
    phi = _fro(T @ D @ TT - np.eye(n)) + _product_bound(n) * _fro(spread)
    return T, _finite_or_inf(phi)


def _relative_factor(phi: np.ndarray) -> np.ndarray:
    """``φ/(1 − φ)``: the relative change a congruence with ``B = I + O(φ)`` can make."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(phi < _PHI_MAX, phi / (1.0 - phi), np.inf)


_MIN_CHUNK = 5000
"""Smallest number of systems per thread worth the thread's overhead."""


def _threaded(
    owner: str,
    fn: Any,
    arrays: tuple[np.ndarray, ...],
    batch: tuple[int, ...],
    workers: int | None,
) -> tuple[np.ndarray, ...]:
    """Apply ``fn`` (arrays of stacks → tuple of batch arrays) in ``workers`` threads.

    numpy's batched linear algebra releases the GIL, so threads over chunks of
    the flattened batch run in parallel. Results have the shape ``batch``.
    """
    if workers is None:
        workers = os.cpu_count() or 1
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise ModelError(f"{owner}: workers must be a positive int or None, got {workers!r}")
    size = math.prod(batch)
    chunks = min(workers, size // _MIN_CHUNK)
    if chunks <= 1:
        return tuple(np.array(np.broadcast_to(r, batch), dtype=r.dtype) for r in fn(*arrays))
    flat = [np.broadcast_to(a, batch + a.shape[-2:]).reshape(-1, *a.shape[-2:]) for a in arrays]
    bounds = np.linspace(0, size, chunks + 1).astype(int)
    with concurrent.futures.ThreadPoolExecutor(chunks) as pool:
        try:
            parts = list(
                pool.map(
                    lambda lo_hi: fn(*(a[lo_hi[0] : lo_hi[1]] for a in flat)), pairwise(bounds)
                )
            )
        except ValueError:  # re-raise with the index in the whole batch, not in the chunk
            _cholesky(owner, flat[0].reshape(batch + flat[0].shape[-2:]))
            raise
    return tuple(np.concatenate(col).reshape(batch) for col in zip(*parts, strict=True))
