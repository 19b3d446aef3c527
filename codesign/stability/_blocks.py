"""CasADi building blocks: :class:`ConstraintBlock`, the symbolic helpers and
:func:`psd_cholesky` (private; re-exported by :mod:`codesign.stability`).

Import convention::

    import codesign as cds
    from codesign.stability import criterion, decay_rate
"""

from __future__ import annotations

import dataclasses
from typing import Any

import casadi as ca
import numpy as np

from codesign._util import positive
from codesign.errors import ModelError
from codesign.stability._numeric import _sym

__all__ = ["ConstraintBlock", "psd_cholesky"]

# ---------------------------------------------------------------------------
# CasADi building blocks
# ---------------------------------------------------------------------------

_SYMBOLIC = (ca.SX, ca.MX)


@dataclasses.dataclass(frozen=True, eq=False)
class ConstraintBlock:
    """Decision variables and constraints that one encoding adds to an NLP.

    A builder stacks blocks (:meth:`concat`) after its own variables and
    constraints: ``x = vertcat(x_own, block.x)``, ``g = vertcat(g_own, block.g)``,
    and the bounds and initial guess likewise.

    Attributes
    ----------
    x : casadi.SX or casadi.MX, shape (n_x, 1)
        The block's new decision variables (a column of symbols).
    x0 : numpy.ndarray, shape (n_x,)
        Initial guess of ``x``.
    lbx, ubx : numpy.ndarray, shape (n_x,)
        Bounds of ``x`` (``±inf`` where free).
    g : casadi.SX or casadi.MX, shape (n_g, 1)
        Constraint expressions, in ``x`` and in whatever ``D``, ``Kp``, ``Kd``
        depend on (other decision variables or parameters).
    lbg, ubg : numpy.ndarray, shape (n_g,)
        Bounds of ``g`` (equal for an equality).
    names : tuple of str
        One name per entry of ``x``, e.g. ``"criterion.alpha_hat"`` or
        ``"criterion.alpha.L[2,1]"``; unique within a block.
    g_names : tuple of str
        One name per entry of ``g``, for reading constraint values and multipliers.
    """

    x: Any
    x0: np.ndarray
    lbx: np.ndarray
    ubx: np.ndarray
    g: Any
    lbg: np.ndarray
    ubg: np.ndarray
    names: tuple[str, ...]
    g_names: tuple[str, ...]

    def __post_init__(self) -> None:
        if not isinstance(self.x, _SYMBOLIC) or not self.x.is_column():
            raise ModelError(f"ConstraintBlock: x must be a CasADi SX/MX column, got {self.x!r}")
        if not self.x.is_valid_input():
            raise ModelError("ConstraintBlock: x must consist of symbols only (an nlpsol input)")
        if not isinstance(self.g, type(self.x)) or not (self.g.is_column() or self.g.numel() == 0):
            raise ModelError(
                f"ConstraintBlock: g must be a column of the same type as x "
                f"({type(self.x).__name__}), got {type(self.g).__name__}"
            )
        n_x, n_g = self.x.numel(), self.g.numel()
        for name, n_expected in (
            ("x0", n_x),
            ("lbx", n_x),
            ("ubx", n_x),
            ("lbg", n_g),
            ("ubg", n_g),
        ):
            arr = np.asarray(getattr(self, name), dtype=float).reshape(-1)
            if arr.size != n_expected:
                raise ModelError(
                    f"ConstraintBlock: {name} must have {n_expected} entries, got {arr.size}"
                )
            object.__setattr__(self, name, arr)
        if len(self.names) != n_x or len(self.g_names) != n_g:
            raise ModelError(
                f"ConstraintBlock: need {n_x} names and {n_g} g_names, "
                f"got {len(self.names)} and {len(self.g_names)}"
            )
        if len(set(self.names)) != n_x:
            dup = sorted({s for s in self.names if self.names.count(s) > 1})
            raise ModelError(f"ConstraintBlock: variable names must be unique, repeated: {dup}")
        if np.any(self.lbx > self.ubx) or np.any(self.lbg > self.ubg):
            raise ModelError("ConstraintBlock: every lower bound must be <= its upper bound")

    @property
    def n_x(self) -> int:
        """Number of decision variables."""
        return int(self.x.numel())

    @property
    def n_g(self) -> int:
        """Number of constraints."""
        return int(self.g.numel())

    @staticmethod
    def concat(*blocks: ConstraintBlock) -> ConstraintBlock:
        """Stack blocks into one (variables, bounds, guesses, constraints, names).

        Parameters
        ----------
        *blocks : ConstraintBlock
            At least one block, all of SX or all of MX.

        Returns
        -------
        ConstraintBlock
            A plain :class:`ConstraintBlock` with everything in the given order.

        Raises
        ------
        ValueError
            If no block is given, the symbol types are mixed, or variable names repeat.
        """
        if not blocks:
            raise ModelError("ConstraintBlock.concat: need at least one block, got none")
        kinds = {type(b.x) for b in blocks}
        if len(kinds) != 1:
            raise ModelError(
                f"ConstraintBlock.concat: cannot mix SX and MX blocks, got "
                f"{sorted(k.__name__ for k in kinds)}"
            )
        kind = kinds.pop()
        gs = [b.g for b in blocks if b.n_g]
        return ConstraintBlock(
            x=ca.vertcat(*[b.x for b in blocks]),
            x0=np.concatenate([b.x0 for b in blocks]),
            lbx=np.concatenate([b.lbx for b in blocks]),
            ubx=np.concatenate([b.ubx for b in blocks]),
            g=ca.vertcat(*gs) if gs else kind(0, 1),
            lbg=np.concatenate([b.lbg for b in blocks]),
            ubg=np.concatenate([b.ubg for b in blocks]),
            names=tuple(s for b in blocks for s in b.names),
            g_names=tuple(s for b in blocks for s in b.g_names),
        )

    def index(self, name: str) -> int:
        """Position of the variable ``name`` in :attr:`x`.

        Raises
        ------
        ValueError
            If no variable has that name.
        """
        try:
            return self.names.index(name)
        except ValueError:
            raise ModelError(
                f"ConstraintBlock: no variable named {name!r}; names start with "
                f"{list(self.names[:6])}"
            ) from None

    def value(self, x: Any, name: str) -> float:
        """Read the variable ``name`` from a numeric value of this block's :attr:`x`.

        Parameters
        ----------
        x : array_like, shape (n_x,)
            A numeric value of :attr:`x` (e.g. the block's slice of a solution).
        name : str
            A variable name from :attr:`names`.

        Returns
        -------
        float
            The value of that variable.
        """
        arr = np.asarray(x, dtype=float).reshape(-1)
        if arr.size != self.n_x:
            raise ModelError(
                f"ConstraintBlock.value: x must have {self.n_x} entries, got {arr.size}"
            )
        return float(arr[self.index(name)])


# ---- symbolic helpers ------------------------------------------------------


def _symbol_class(*values: Any) -> type:
    """``ca.MX`` if any value is MX, else ``ca.SX``."""
    return ca.MX if any(isinstance(v, ca.MX) for v in values) else ca.SX


def _as_symbolic(owner: str, name: str, value: Any, cls: type) -> Any:
    """Convert ``value`` (SX, MX, DM or array) to a square matrix of class ``cls``."""
    if isinstance(value, _SYMBOLIC):
        out = value
    else:
        try:
            out = cls(ca.DM(np.asarray(value, dtype=float)))
        except (TypeError, ValueError, NotImplementedError, RuntimeError) as exc:
            raise ModelError(f"{owner}: {name} must be a CasADi or numeric matrix") from exc
    if out.size1() != out.size2() or out.size1() == 0:
        raise ModelError(f"{owner}: {name} must be square n x n, got {out.size1()}x{out.size2()}")
    return out


def _tril_pairs(n: int) -> list[tuple[int, int]]:
    """Lower-triangle index pairs ``(i, j)``, ``i ≥ j``, row by row."""
    return [(i, j) for i in range(n) for j in range(i + 1)]


def _tril_vector(X: Any) -> Any:
    """The lower triangle of ``X`` as a column, in :func:`_tril_pairs` order."""
    n = X.size1()
    return ca.vec(X)[[i + j * n for i, j in _tril_pairs(n)]]


def _tril_matrix(v: Any, n: int, symmetric: bool = False) -> Any:
    """Matrix from a lower-triangle vector (lower-triangular, or its symmetric fill)."""
    rows, cols = [], []
    for k, (i, j) in enumerate(_tril_pairs(n)):
        rows.append(i + j * n)
        cols.append(k)
        if symmetric and i != j:
            rows.append(j + i * n)
            cols.append(k)
    T = ca.DM.triplet(rows, cols, ca.DM.ones(len(rows)), n * n, n * (n + 1) // 2)
    return ca.reshape(ca.mtimes(T, v), n, n)


def _symbolic_cholesky(X: Any) -> list[list[Any]]:
    """Lower Cholesky factor of a symbolic SPD matrix, as nested lists of scalars."""
    n = X.size1()
    L: list[list[Any]] = [[0.0] * n for _ in range(n)]
    for j in range(n):
        s = X[j, j]
        for k in range(j):
            s = s - L[j][k] ** 2
        L[j][j] = ca.sqrt(s)
        for i in range(j + 1, n):
            s = X[i, j]
            for k in range(j):
                s = s - L[i][k] * L[j][k]
            L[i][j] = s / L[j][j]
    return L


def _symbolic_forward(L: list[list[Any]], B: Any) -> Any:
    """``L⁻¹ B`` by forward substitution with the nested-list factor ``L``."""
    rows: list[Any] = []
    for i in range(len(L)):
        r = B[i, :]
        for k in range(i):
            r = r - L[i][k] * rows[k]
        rows.append(r / L[i][i])
    return ca.vertcat(*rows)


def _symbolic_congruence(L: list[list[Any]], X: Any) -> Any:
    """``L⁻¹ X L⁻ᵀ`` with the nested-list factor ``L``."""
    Y = _symbolic_forward(L, X)
    return _symbolic_forward(L, Y.T).T


def _cholesky_guess(X: np.ndarray, eps: float) -> np.ndarray:
    """Lower-triangle vector of a Cholesky factor of ``X`` (shifted to be SPD), diag ≥ eps."""
    Xs = _sym(np.asarray(X, dtype=float))
    n = Xs.shape[0]
    lam = np.linalg.eigvalsh(Xs)
    floor = max(eps**2, 1e-12 * max(1.0, float(np.max(np.abs(lam)))))
    shift = max(0.0, floor - lam[0])
    L = np.linalg.cholesky(Xs + shift * np.eye(n))
    idx = np.arange(n)
    L[idx, idx] = np.maximum(L[idx, idx], eps)
    return np.array([L[i, j] for i, j in _tril_pairs(n)])


# ---- encodings ---------------------------------------------------------------


def psd_cholesky(X: Any, name: str, eps: float = 1e-8, X0: Any = None) -> ConstraintBlock:
    """Encode ``X ⪰ 0`` as ``X = L Lᵀ`` with a lower-triangular slack ``L``.

    Parameters
    ----------
    X : casadi.SX, casadi.MX or array_like, shape (n, n)
        The matrix to constrain; only its symmetric part ``(X + Xᵀ)/2`` is used.
        It should be non-dimensional and of order one, since ``eps`` is absolute.
    name : str
        Prefix of the slack's symbol and of the variable and constraint names.
    eps : float, optional
        Lower bound of the diagonal of ``L`` [-]. Bounded away from 0, it keeps
        the factor unique and its Jacobian regular, and makes the constraint
        ``X ≻ 0`` (every Cholesky pivot of ``X`` is at least ``eps²``).
    X0 : array_like, shape (n, n), optional
        Numeric value of ``X`` at the initial point; the guess of ``L`` is its
        Cholesky factor (after a shift if needed). Default: ``L = I``.

    Returns
    -------
    ConstraintBlock
        ``n(n+1)/2`` variables (``name.L[i,j]``, ``i ≥ j``) and as many equality
        constraints ``tril((X + Xᵀ)/2 − L Lᵀ) = 0`` (``name.X-LLT[i,j]``).

    Raises
    ------
    codesign.errors.ModelError
        If ``X`` is not square, ``name`` is empty or ``eps`` is not positive.
    """
    owner = "psd_cholesky"
    if not isinstance(name, str) or not name:
        raise ModelError(f"{owner}: name must be a non-empty string, got {name!r}")
    eps = positive(owner, "eps", eps, "-")
    cls = _symbol_class(X)
    X = _as_symbolic(owner, "X", X, cls)
    n = X.size1()
    pairs = _tril_pairs(n)
    m = len(pairs)
    v = cls.sym(f"{name}.L", m)
    L = _tril_matrix(v, n)
    g = _tril_vector(0.5 * (X + X.T) - ca.mtimes(L, L.T))
    diag = np.array([i == j for i, j in pairs])
    if X0 is None:
        x0 = np.where(diag, 1.0, 0.0)
    else:
        X0 = np.asarray(X0, dtype=float)
        if X0.shape != (n, n):
            raise ModelError(f"{owner}: X0 must have shape ({n}, {n}), got {X0.shape}")
        x0 = _cholesky_guess(X0, eps)
    return ConstraintBlock(
        x=v,
        x0=x0,
        lbx=np.where(diag, eps, -np.inf),
        ubx=np.full(m, np.inf),
        g=g,
        lbg=np.zeros(m),
        ubg=np.zeros(m),
        names=tuple(f"{name}.L[{i},{j}]" for i, j in pairs),
        g_names=tuple(f"{name}.X-LLT[{i},{j}]" for i, j in pairs),
    )
