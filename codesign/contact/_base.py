"""Shared machinery of the contact laws: input handling, validation, :class:`ContactLaw`
and the Hertz normal law (private; re-exported by :mod:`codesign.contact`).

Import convention::

    import codesign as cds
    from codesign.contact import ContactLaw
"""

from __future__ import annotations

import abc
import dataclasses
import math
from typing import Any

import casadi as ca
import numpy as np

from codesign.errors import ModelError

__all__ = ["DAMPING_MODES", "PAIRINGS", "ContactLaw"]

DAMPING_MODES = ("linear", "scaled")
"""Damping weights: ``"linear"`` (w = 1) or ``"scaled"`` by ``dn`` (w = δn; multi-contact paper)."""

PAIRINGS = ("elastic-rigid", "identical")
"""Body pairings of the Hertz constants: the papers' elastic-on-rigid, or two identical bodies."""

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


# ---------------------------------------------------------------------------
# backend dispatch: the only place that knows numpy from CasADi
# ---------------------------------------------------------------------------


def _is_casadi(x: Any) -> bool:
    """Return True if ``x`` is a CasADi matrix (SX, MX or DM)."""
    return isinstance(x, _CASADI_TYPES)


def _inputs(owner: str, **values: Any) -> tuple[bool, list[Any]]:
    """Bring the arguments of one call to a common backend.

    Returns ``(symbolic, values)``. If any value is a CasADi matrix the call is
    symbolic: CasADi values are kept, numeric scalars become floats (a numpy array
    of more than one element cannot be mixed with CasADi and raises). Otherwise
    every value becomes a float numpy array.
    """
    symbolic = any(_is_casadi(v) for v in values.values())
    out: list[Any] = []
    for name, v in values.items():
        if _is_casadi(v):
            out.append(v)
            continue
        try:
            arr = np.asarray(v, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ModelError(f"{owner}: {name} must be a number or array, got {v!r}") from exc
        if symbolic:
            if arr.size != 1:
                raise ModelError(
                    f"{owner}: {name} is a numpy array of shape {arr.shape} mixed with CasADi "
                    "inputs; pass CasADi matrices or scalars instead"
                )
            out.append(float(arr.reshape(())))
        else:
            out.append(arr)
    return symbolic, out


def _sqrt(x: Any, symbolic: bool) -> Any:
    return ca.sqrt(x) if symbolic else np.sqrt(x)


def _finish(value: Any, symbolic: bool, *like: Any) -> Any:
    """Return a CasADi value as is, a numeric one broadcast against ``like`` (0-d → float)."""
    if symbolic:
        return value
    value = np.asarray(value, dtype=float)
    shape = np.broadcast_shapes(value.shape, *(np.shape(x) for x in like))
    if value.shape != shape:
        value = np.broadcast_to(value, shape).copy()
    return float(value) if value.ndim == 0 else value


def _matrix2(k11: Any, k12: Any, k21: Any, k22: Any, symbolic: bool, *like: Any) -> Any:
    """Assemble ``[[k11, k12], [k21, k22]]``: a 2×2 CasADi matrix or a (..., 2, 2) array."""
    if symbolic:
        if any(_is_casadi(x) and x.numel() != 1 for x in (k11, k12, k21, k22, *like)):
            raise ModelError("stiffness: CasADi inputs must be scalars (one contact per call)")
        m = ca.vertcat(ca.horzcat(k11, k12), ca.horzcat(k21, k22))
        kinds = [type(x) for x in like if isinstance(x, (ca.SX, ca.MX))]
        return kinds[0](m) if kinds and isinstance(m, ca.DM) else m
    entries = np.broadcast_arrays(*(np.asarray(k, dtype=float) for k in (k11, k12, k21, k22)))
    shape = np.broadcast_shapes(entries[0].shape, *(np.shape(x) for x in like))
    entries = [np.broadcast_to(e, shape) for e in entries]
    return np.stack(
        [np.stack(entries[:2], axis=-1), np.stack(entries[2:], axis=-1)],
        axis=-2,
    )


def _check_numeric(owner: str, name: str, x: Any, unit: str, strict: bool) -> None:
    """Raise unless every element of a numeric ``x`` is finite and > 0 (``strict``) or ≥ 0.

    CasADi values cannot be checked and pass.
    """
    if _is_casadi(x):
        return
    x = np.asarray(x)
    bad = ~np.isfinite(x) | ((x <= 0) if strict else (x < 0))
    if np.any(bad):
        relation = "> 0" if strict else ">= 0"
        raise ModelError(
            f"{owner}: {name} must be finite and {relation} [{unit}], got {x[bad].flat[0]!r}"
        )


def _check_state(owner: str, R: Any, dn: Any, dn_strict: bool = False) -> None:
    """Check a contact state: effective radius ``R > 0`` [m] and penetration ``dn ≥ 0`` [m]."""
    _check_numeric(owner, "R", R, "m", strict=True)
    _check_numeric(owner, "dn", dn, "m", strict=dn_strict)


# ---------------------------------------------------------------------------
# parameter validation
# ---------------------------------------------------------------------------


def _real(owner: str, name: str, value: Any, unit: str) -> float:
    if isinstance(value, bool):
        raise ModelError(f"{owner}: {name} must be a real number [{unit}], got {value!r}")
    try:
        x = float(value)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"{owner}: {name} must be a real number [{unit}], got {value!r}") from exc
    if not math.isfinite(x):
        raise ModelError(f"{owner}: {name} must be finite [{unit}], got {value!r}")
    return x


def _validate(law: Any, positive: dict[str, str], nonnegative: dict[str, str]) -> None:
    """Check and coerce the fields of a frozen law dataclass in place."""
    owner = type(law).__name__
    for name, unit in positive.items():
        x = _real(owner, name, getattr(law, name), unit)
        if x <= 0:
            raise ModelError(f"{owner}: {name} must be > 0 [{unit}], got {x!r}")
        object.__setattr__(law, name, x)
    for name, unit in nonnegative.items():
        x = _real(owner, name, getattr(law, name), unit)
        if x < 0:
            raise ModelError(f"{owner}: {name} must be >= 0 [{unit}], got {x!r}")
        object.__setattr__(law, name, x)
    if getattr(law, "damping", None) not in DAMPING_MODES:
        raise ModelError(f"{owner}: damping must be one of {DAMPING_MODES}, got {law.damping!r}")
    if hasattr(law, "nu"):
        nu = _real(owner, "nu", law.nu, "-")
        if not -1.0 < nu <= 0.5:
            raise ModelError(f"{owner}: nu (Poisson ratio) must be in (-1, 0.5] [-], got {nu!r}")
        object.__setattr__(law, "nu", nu)
    if hasattr(law, "pairing") and law.pairing not in PAIRINGS:
        raise ModelError(f"{owner}: pairing must be one of {PAIRINGS}, got {law.pairing!r}")


def _need(owner: str, **values: Any) -> None:
    missing = [name for name, v in values.items() if v is None]
    if missing:
        raise ModelError(
            f"{owner}: this law's friction bound depends on the contact state; "
            f"pass {', '.join(missing)} (R: effective radius [m], dn: penetration [m])"
        )


# ---------------------------------------------------------------------------
# the interface
# ---------------------------------------------------------------------------


class ContactLaw(abc.ABC):
    """Interface of a contact law (docs/theory/contact.rst).

    Attributes
    ----------
    mu : float
        Coulomb friction coefficient [-]; the law is valid while ``|f_t| ≤ μ f_n``.

    Notes
    -----
    Arguments named ``R`` are effective radii [m], ``dn`` normal penetrations [m]
    (``≥ 0``), ``dt`` tangential displacements [m], ``dn_dot``/``dt_dot`` their
    rates [m/s], ``c`` loading-path slopes ``δt/δn`` [-], ``f_n``/``f_t`` forces
    [N]. Each may be a float, a numpy array (broadcast) or a CasADi scalar.
    """

    mu: float

    @abc.abstractmethod
    def normal_force(self, R: Any, dn: Any, dn_dot: Any = 0.0) -> Any:
        """Normal force ``f_n`` [N] (elastic + damping), positive pushes the bodies apart."""

    @abc.abstractmethod
    def tangential_force(self, R: Any, dn: Any, dt: Any, dt_dot: Any = 0.0) -> Any:
        """Tangential force ``f_t`` [N] (elastic + damping)."""

    @abc.abstractmethod
    def stiffness(self, R: Any, dn: Any, c: Any) -> Any:
        """Contact stiffness ``∂(f_t, f_n)/∂(δt, δn)`` [N/m] at ``δt = c·δn``.

        Rows ``(f_t, f_n)``, columns ``(δt, δn)``; elastic parts only (the damping
        terms vanish at rest). Shape ``(..., 2, 2)`` for numpy, 2×2 for CasADi.
        """

    @abc.abstractmethod
    def penetration(self, R: Any, f_n: Any, f_t: Any) -> tuple[Any, Any]:
        """Inverse law: forces [N] at rest → ``(dn [m], c [-])`` on the loading path."""

    @abc.abstractmethod
    def slope_bound(self, R: Any = None, dn: Any = None) -> Any:
        """Largest ``|c|`` [-] on the loading path allowed by ``|f_t| ≤ μ f_n``."""

    @abc.abstractmethod
    def pd_slope_bound(self) -> float:
        """``|c|`` [-] below which the symmetric part of the stiffness is positive definite.

        ``math.inf`` when it is positive definite for every ``c``.
        """

    @abc.abstractmethod
    def force_ratio(self, c: Any, R: Any = None, dn: Any = None) -> Any:
        """``f_t/f_n = tan φ`` [-] on the loading path ``δt = c·δn`` (φ: force to normal)."""

    def describe(self) -> dict[str, float | str]:
        """Parameters of the law, for a results file.

        Returns
        -------
        dict of str to float or str
            ``"law"`` (the class name) and every field, in SI units as documented
            on the class.
        """
        out: dict[str, float | str] = {"law": type(self).__name__}
        for f in dataclasses.fields(self):
            out[f.name] = getattr(self, f.name)
        return out

    # ---- helpers shared by the laws (attributes b_n, b_t, damping) ----

    def _weight(self, dn: Any) -> Any:
        """Damping weight ``w``: 1 (linear) or ``dn`` (scaled, the multi-contact paper)."""
        return 1.0 if self.damping == "linear" else dn


class _Hertz(ContactLaw):
    """Hertz normal law shared by :class:`HertzWalton` and :class:`HertzCoulomb`.

    Subclasses are dataclasses with fields ``G``, ``nu``, ``mu``, ``b_n``, ``b_t``,
    ``damping`` and ``pairing``.
    """

    G: float
    nu: float
    b_n: float
    b_t: float
    damping: str
    pairing: str

    def _scale(self) -> float:
        return 1.0 if self.pairing == "elastic-rigid" else 0.5

    def _k_n(self, R: Any, symbolic: bool) -> Any:
        """Hertz coefficient ``k_n = 8 G √R / (3 (1 − ν))`` [N/m^1.5] (halved if identical)."""
        return self._scale() * 8.0 * self.G * _sqrt(R, symbolic) / (3.0 * (1.0 - self.nu))

    def normal_force(self, R: Any, dn: Any, dn_dot: Any = 0.0) -> Any:
        """Normal force ``f_n = k_n δn^{3/2} + b_n w δn'`` [N].

        Parameters
        ----------
        R : float, array or CasADi
            Effective radius [m], ``> 0``.
        dn : float, array or CasADi
            Normal penetration [m], ``≥ 0``.
        dn_dot : float, array or CasADi, optional
            Penetration rate [m/s].

        Returns
        -------
        float, array or CasADi
            Normal force [N].
        """
        owner = f"{type(self).__name__}.normal_force"
        sym, (R, dn, dn_dot) = _inputs(owner, R=R, dn=dn, dn_dot=dn_dot)
        _check_state(owner, R, dn)
        f = self._k_n(R, sym) * dn * _sqrt(dn, sym) + self.b_n * self._weight(dn) * dn_dot
        return _finish(f, sym, R, dn, dn_dot)

    def _penetration_n(self, owner: str, sym: bool, R: Any, f_n: Any) -> Any:
        _check_numeric(owner, "R", R, "m", strict=True)
        _check_numeric(owner, "f_n", f_n, "N", strict=True)
        return (f_n / self._k_n(R, sym)) ** (2.0 / 3.0)
