"""Contact laws: normal and tangential force of one compliant frictional contact.

A contact law maps the normal overlap (penetration) ``dn`` [m] and the tangential
displacement ``dt`` [m] of one contact, and their rates, to the normal force
``f_n`` [N] and the tangential force ``f_t`` [N] (MODEL.md §3). Every law offers
the same small interface, :class:`ContactLaw`:

``normal_force``, ``tangential_force``, ``stiffness`` (the 2×2 Jacobian
``∂(f_t, f_n)/∂(δt, δn)`` on Walton's linear loading path ``δt = c·δn``),
``penetration`` (the inverse law), ``slope_bound`` (friction), ``pd_slope_bound``
(Prop. III.2), ``force_ratio`` (``tan φ``) and ``describe``.

``R`` [m] is the effective radius of the contact (:func:`effective_radius`), a
per-contact quantity, so it is always the first argument (laws that do not need
it accept and ignore it). Every method accepts Python floats, numpy arrays
(broadcast against each other; ``stiffness`` returns shape ``(..., 2, 2)``) and
CasADi ``SX``/``MX``/``DM`` (``stiffness`` takes scalars and returns a 2×2 CasADi
matrix; the other methods also act elementwise on CasADi column vectors).
Numeric inputs are checked (``R > 0``, ``dn ≥ 0``, ``f_n > 0``); symbolic ones
cannot be, so NLPs must bound ``dn`` away from 0 themselves.

Three laws are provided:

- :class:`HertzWalton`: Hertz normal law and Walton's tangential law (seed 001
  eqs. 1 and 3), the model of the project;
- :class:`LinearSpring`: linear normal and tangential springs;
- :class:`HertzCoulomb`: Hertz normal law with a stiff tangential stick spring, a
  regularised "Coulomb-rigid" contact.

Import convention::

    import codesign as cds
    from codesign.contact import HertzWalton, effective_radius

    law = HertzWalton(G=25.86e9, nu=0.33, mu=0.3)
    R = effective_radius(rho=0.08, r=0.03)          # [m]
    K = law.stiffness(R, dn=1e-6, c=0.2)            # 2×2 [N/m]
"""

from __future__ import annotations

import abc
import dataclasses
import math
from typing import Any

import casadi as ca
import numpy as np

from codesign.errors import ModelError

__all__ = [
    "ContactLaw",
    "HertzCoulomb",
    "HertzWalton",
    "LinearSpring",
    "aluminium_6063_t5",
    "effective_radius",
    "effective_radius_from_curvature",
    "rubber_like",
]

DAMPING_MODES = ("linear", "scaled")
"""Damping weights: ``"linear"`` (w = 1) or ``"scaled"`` by ``dn`` (w = δn, seed 002)."""

PAIRINGS = ("elastic-rigid", "identical")
"""Body pairings of the Hertz constants: the seeds' elastic-on-rigid, or two identical bodies."""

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
    """Interface of a contact law (MODEL.md §3).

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
        """Damping weight ``w``: 1 (linear) or ``dn`` (scaled, seed 002)."""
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


# ---------------------------------------------------------------------------
# the laws
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class HertzWalton(_Hertz):
    r"""Hertz normal law with Walton's tangential law (seed 001 eqs. 1, 3; MODEL.md §3).

    .. math::

        f_n = k_n \delta_n^{3/2} + b_n w \dot\delta_n, \qquad
        f_t = k_t \sqrt{\delta_n}\,\delta_t + b_t w \dot\delta_t,

        k_n = \frac{8 G \sqrt{R}}{3 (1 - \nu)}, \qquad
        k_t = \frac{16 G \sqrt{R}}{3 (2 - \nu)},

    with ``w = 1`` (``damping="linear"``) or ``w = δn`` (``"scaled"``, seed 002).

    Parameters
    ----------
    G : float
        Shear modulus [Pa], ``> 0``.
    nu : float
        Poisson ratio [-], in ``(-1, 0.5]``.
    mu : float
        Friction coefficient [-], ``> 0``.
    b_n : float, optional
        Normal damping [N·s/m] (``"scaled"``: [N·s/m²]), ``≥ 0``. Default 0.
    b_t : float, optional
        Tangential damping [N·s/m] (``"scaled"``: [N·s/m²]), ``≥ 0``. Default 0.
    damping : {"linear", "scaled"}, optional
        Damping weight ``w``: 1, or ``δn`` (Hunt–Crossley style). Default "linear".
    pairing : {"elastic-rigid", "identical"}, optional
        ``"elastic-rigid"``: the seeds' constants (an elastic body pressed by a
        rigid one). ``"identical"``: two identical elastic bodies, both constants
        halved; ``k_t/k_n``, the friction and PD slope bounds are unchanged.

    Raises
    ------
    ModelError
        A parameter out of range; the message names it and its value.

    Notes
    -----
    Valid while ``δn > 0`` and ``|f_t| ≤ μ f_n``, i.e. ``|c| ≤ μ(2−ν)/(2(1−ν))``
    on the loading path. ``k_n`` is Hertz's ``(4/3) E* √R`` with
    ``E* = 2G/(1−ν)``; ``∂f_t/∂δt`` is Mindlin's tangential stiffness
    ``8 G a/(2−ν)`` (``a = √(Rδn)``) integrated along ``δt = c·δn``.
    """

    G: float
    nu: float
    mu: float
    b_n: float = 0.0
    b_t: float = 0.0
    damping: str = "linear"
    pairing: str = "elastic-rigid"

    def __post_init__(self) -> None:
        _validate(self, {"G": "Pa", "mu": "-"}, {"b_n": "N·s/m", "b_t": "N·s/m"})

    def _k_t(self, R: Any, symbolic: bool) -> Any:
        """Walton coefficient ``k_t = 16 G √R / (3 (2 − ν))`` [N/m^1.5] (halved if identical)."""
        return self._scale() * 16.0 * self.G * _sqrt(R, symbolic) / (3.0 * (2.0 - self.nu))

    def tangential_force(self, R: Any, dn: Any, dt: Any, dt_dot: Any = 0.0) -> Any:
        """Tangential force ``f_t = k_t √δn δt + b_t w δt'`` [N].

        Parameters
        ----------
        R : float, array or CasADi
            Effective radius [m].
        dn : float, array or CasADi
            Normal penetration [m], ``≥ 0``.
        dt : float, array or CasADi
            Tangential displacement [m].
        dt_dot : float, array or CasADi, optional
            Tangential displacement rate [m/s].

        Returns
        -------
        float, array or CasADi
            Tangential force [N].
        """
        owner = "HertzWalton.tangential_force"
        sym, (R, dn, dt, dt_dot) = _inputs(owner, R=R, dn=dn, dt=dt, dt_dot=dt_dot)
        _check_state(owner, R, dn)
        f = self._k_t(R, sym) * _sqrt(dn, sym) * dt + self.b_t * self._weight(dn) * dt_dot
        return _finish(f, sym, R, dn, dt, dt_dot)

    def stiffness(self, R: Any, dn: Any, c: Any) -> Any:
        """Prop. III.1: ``4G√(Rδn) [[4/(3(2−ν)), 2c/(3(2−ν))], [0, 1/(1−ν)]]`` [N/m].

        Halved for ``pairing="identical"``. See :meth:`ContactLaw.stiffness`.
        """
        owner = "HertzWalton.stiffness"
        sym, (R, dn, c) = _inputs(owner, R=R, dn=dn, c=c)
        _check_state(owner, R, dn)
        root = _sqrt(dn, sym)
        k_t = self._k_t(R, sym)
        k_tt = k_t * root  # ∂f_t/∂δt
        k_tn = 0.5 * k_t * c * root  # ∂f_t/∂δn at δt = c δn
        k_nn = 1.5 * self._k_n(R, sym) * root  # ∂f_n/∂δn; ∂f_n/∂δt = 0
        return _matrix2(k_tt, k_tn, 0.0 * c, k_nn, sym, R, dn, c)

    def penetration(self, R: Any, f_n: Any, f_t: Any) -> tuple[Any, Any]:
        """Inverse law: ``δn = (f_n/k_n)^{2/3}``, ``c = f_t/(k_t δn^{3/2})``.

        Parameters
        ----------
        R : float, array or CasADi
            Effective radius [m].
        f_n : float, array or CasADi
            Normal force [N], ``> 0``.
        f_t : float, array or CasADi
            Tangential force [N].

        Returns
        -------
        dn : float, array or CasADi
            Normal penetration [m].
        c : float, array or CasADi
            Loading-path slope ``δt/δn`` [-].
        """
        owner = "HertzWalton.penetration"
        sym, (R, f_n, f_t) = _inputs(owner, R=R, f_n=f_n, f_t=f_t)
        dn = self._penetration_n(owner, sym, R, f_n)
        c = f_t / (self._k_t(R, sym) * dn * _sqrt(dn, sym))
        return _finish(dn, sym, R, f_t), _finish(c, sym, R, f_n)

    def slope_bound(self, R: Any = None, dn: Any = None) -> float:
        """Walton's friction bound ``|c| ≤ μ (2 − ν) / (2 (1 − ν))`` [-]; R, dn ignored."""
        return self.mu * (2.0 - self.nu) / (2.0 * (1.0 - self.nu))

    def pd_slope_bound(self) -> float:
        """Prop. III.2: ``(K)_s ≻ 0`` iff ``|c| < 2 √(3 (2 − ν) / (1 − ν))`` [-]."""
        return 2.0 * math.sqrt(3.0 * (2.0 - self.nu) / (1.0 - self.nu))

    def force_ratio(self, c: Any, R: Any = None, dn: Any = None) -> Any:
        """``tan φ = f_t/f_n = 2 c (1 − ν)/(2 − ν)`` [-]; R, dn ignored."""
        sym, (c,) = _inputs("HertzWalton.force_ratio", c=c)
        return _finish(2.0 * c * (1.0 - self.nu) / (2.0 - self.nu), sym)


@dataclasses.dataclass(frozen=True)
class LinearSpring(ContactLaw):
    """Linear normal and tangential springs: ``f_n = k_n δn``, ``f_t = k_t δt`` (+ damping).

    Parameters
    ----------
    k_n : float
        Normal stiffness [N/m], ``> 0``.
    k_t : float
        Tangential stiffness [N/m], ``> 0``.
    mu : float
        Friction coefficient [-], ``> 0``.
    b_n, b_t : float, optional
        Normal and tangential damping [N·s/m] (``"scaled"``: [N·s/m²]). Default 0.
    damping : {"linear", "scaled"}, optional
        Damping weight ``w``: 1, or ``δn``. Default "linear".

    Raises
    ------
    ModelError
        A parameter out of range; the message names it and its value.

    Notes
    -----
    The effective radius ``R`` is accepted by every method and ignored (its shape
    still takes part in broadcasting). The stiffness is ``diag(k_t, k_n)``,
    symmetric positive definite for every ``c``.
    """

    k_n: float
    k_t: float
    mu: float
    b_n: float = 0.0
    b_t: float = 0.0
    damping: str = "linear"

    def __post_init__(self) -> None:
        _validate(self, {"k_n": "N/m", "k_t": "N/m", "mu": "-"}, {"b_n": "N·s/m", "b_t": "N·s/m"})

    def normal_force(self, R: Any, dn: Any, dn_dot: Any = 0.0) -> Any:
        """Normal force ``f_n = k_n δn + b_n w δn'`` [N]; see :meth:`HertzWalton.normal_force`."""
        owner = "LinearSpring.normal_force"
        sym, (R, dn, dn_dot) = _inputs(owner, R=R, dn=dn, dn_dot=dn_dot)
        _check_numeric(owner, "dn", dn, "m", strict=False)
        f = self.k_n * dn + self.b_n * self._weight(dn) * dn_dot
        return _finish(f, sym, R, dn, dn_dot)

    def tangential_force(self, R: Any, dn: Any, dt: Any, dt_dot: Any = 0.0) -> Any:
        """Tangential force ``f_t = k_t δt + b_t w δt'`` [N]."""
        owner = "LinearSpring.tangential_force"
        sym, (R, dn, dt, dt_dot) = _inputs(owner, R=R, dn=dn, dt=dt, dt_dot=dt_dot)
        _check_numeric(owner, "dn", dn, "m", strict=False)
        f = self.k_t * dt + self.b_t * self._weight(dn) * dt_dot
        return _finish(f, sym, R, dn, dt, dt_dot)

    def stiffness(self, R: Any, dn: Any, c: Any) -> Any:
        """``[[k_t, 0], [0, k_n]]`` [N/m]; see :meth:`ContactLaw.stiffness`."""
        owner = "LinearSpring.stiffness"
        sym, (R, dn, c) = _inputs(owner, R=R, dn=dn, c=c)
        _check_numeric(owner, "dn", dn, "m", strict=False)
        return _matrix2(self.k_t, 0.0, 0.0, self.k_n, sym, R, dn, c)

    def penetration(self, R: Any, f_n: Any, f_t: Any) -> tuple[Any, Any]:
        """Inverse law: ``δn = f_n/k_n``, ``c = (f_t/k_t)/δn`` (``f_n > 0`` [N])."""
        owner = "LinearSpring.penetration"
        sym, (R, f_n, f_t) = _inputs(owner, R=R, f_n=f_n, f_t=f_t)
        _check_numeric(owner, "f_n", f_n, "N", strict=True)
        dn = f_n / self.k_n
        c = (f_t / self.k_t) / dn
        return _finish(dn, sym, R, f_t), _finish(c, sym, R)

    def slope_bound(self, R: Any = None, dn: Any = None) -> float:
        """Friction bound ``|c| ≤ μ k_n / k_t`` [-]; R, dn ignored."""
        return self.mu * self.k_n / self.k_t

    def pd_slope_bound(self) -> float:
        """``math.inf``: the stiffness is diagonal positive, PD for every ``c``."""
        return math.inf

    def force_ratio(self, c: Any, R: Any = None, dn: Any = None) -> Any:
        """``f_t/f_n = c k_t / k_n`` [-]; R, dn ignored."""
        sym, (c,) = _inputs("LinearSpring.force_ratio", c=c)
        return _finish(c * self.k_t / self.k_n, sym)


@dataclasses.dataclass(frozen=True)
class HertzCoulomb(_Hertz):
    """Hertz normal law with a stiff tangential stick spring ("Coulomb-rigid", regularised).

    ``f_n = k_n δn^{3/2} + b_n w δn'`` as in :class:`HertzWalton` and
    ``f_t = k_stick δt + b_t w δt'``. Rigid Coulomb friction (no tangential motion
    while ``|f_t| < μ f_n``) is the limit ``k_stick → ∞``; a finite ``k_stick``
    keeps the law C² and the linearisation finite.

    Parameters
    ----------
    G : float
        Shear modulus [Pa], ``> 0``.
    nu : float
        Poisson ratio [-], in ``(-1, 0.5]``.
    mu : float
        Friction coefficient [-], ``> 0``.
    k_stick : float, optional
        Tangential stick stiffness [N/m], ``> 0``. Default 1e6 N/m: rigid next to
        soft (rubber-like) contacts, but *softer* than the Hertz normal stiffness
        ``1.5 k_n √δn`` of metal contacts (aluminium, R = 10 mm, δn = 1 µm:
        ~1.5e7 N/m). To approximate the rigid limit choose it ≥ 10× the normal
        stiffness at the operating point.
    b_n, b_t : float, optional
        Normal and tangential damping [N·s/m] (``"scaled"``: [N·s/m²]). Default 0.
    damping : {"linear", "scaled"}, optional
        Damping weight ``w``: 1, or ``δn``. Default "linear".
    pairing : {"elastic-rigid", "identical"}, optional
        Hertz constant of the normal law, as in :class:`HertzWalton` (``k_stick``
        is not affected).

    Raises
    ------
    ModelError
        A parameter out of range; the message names it and its value.

    Notes
    -----
    The friction bound on the loading slope depends on the penetration,
    ``|c| ≤ μ k_n √δn / k_stick``, so :meth:`slope_bound` and :meth:`force_ratio`
    need ``R`` and ``dn``. The stiffness ``diag(k_stick, 1.5 k_n √δn)`` is
    symmetric positive definite for every ``c``.
    """

    G: float
    nu: float
    mu: float
    k_stick: float = 1.0e6
    b_n: float = 0.0
    b_t: float = 0.0
    damping: str = "linear"
    pairing: str = "elastic-rigid"

    def __post_init__(self) -> None:
        _validate(
            self,
            {"G": "Pa", "mu": "-", "k_stick": "N/m"},
            {"b_n": "N·s/m", "b_t": "N·s/m"},
        )

    def tangential_force(self, R: Any, dn: Any, dt: Any, dt_dot: Any = 0.0) -> Any:
        """Tangential force ``f_t = k_stick δt + b_t w δt'`` [N]."""
        owner = "HertzCoulomb.tangential_force"
        sym, (R, dn, dt, dt_dot) = _inputs(owner, R=R, dn=dn, dt=dt, dt_dot=dt_dot)
        _check_state(owner, R, dn)
        f = self.k_stick * dt + self.b_t * self._weight(dn) * dt_dot
        return _finish(f, sym, R, dn, dt, dt_dot)

    def stiffness(self, R: Any, dn: Any, c: Any) -> Any:
        """``[[k_stick, 0], [0, 1.5 k_n √δn]]`` [N/m]; see :meth:`ContactLaw.stiffness`."""
        owner = "HertzCoulomb.stiffness"
        sym, (R, dn, c) = _inputs(owner, R=R, dn=dn, c=c)
        _check_state(owner, R, dn)
        k_nn = 1.5 * self._k_n(R, sym) * _sqrt(dn, sym)
        return _matrix2(self.k_stick, 0.0, 0.0, k_nn, sym, R, dn, c)

    def penetration(self, R: Any, f_n: Any, f_t: Any) -> tuple[Any, Any]:
        """Inverse law: ``δn = (f_n/k_n)^{2/3}``, ``c = f_t/(k_stick δn)``."""
        owner = "HertzCoulomb.penetration"
        sym, (R, f_n, f_t) = _inputs(owner, R=R, f_n=f_n, f_t=f_t)
        dn = self._penetration_n(owner, sym, R, f_n)
        c = f_t / (self.k_stick * dn)
        return _finish(dn, sym, R, f_t), _finish(c, sym, R, f_n)

    def slope_bound(self, R: Any = None, dn: Any = None) -> Any:
        """Friction bound ``|c| ≤ μ k_n √δn / k_stick`` [-]; needs ``R`` [m] and ``dn`` [m]."""
        owner = "HertzCoulomb.slope_bound"
        _need(owner, R=R, dn=dn)
        sym, (R, dn) = _inputs(owner, R=R, dn=dn)
        _check_state(owner, R, dn)
        return _finish(self.mu * self._k_n(R, sym) * _sqrt(dn, sym) / self.k_stick, sym, R, dn)

    def pd_slope_bound(self) -> float:
        """``math.inf``: the stiffness is diagonal positive, PD for every ``c``."""
        return math.inf

    def force_ratio(self, c: Any, R: Any = None, dn: Any = None) -> Any:
        """``f_t/f_n = k_stick c / (k_n √δn)`` [-]; needs ``R`` [m] and ``dn`` [m] (> 0)."""
        owner = "HertzCoulomb.force_ratio"
        _need(owner, R=R, dn=dn)
        sym, (c, R, dn) = _inputs(owner, c=c, R=R, dn=dn)
        _check_state(owner, R, dn, dn_strict=True)
        return _finish(self.k_stick * c / (self._k_n(R, sym) * _sqrt(dn, sym)), sym, c, R, dn)


# ---------------------------------------------------------------------------
# effective radius
# ---------------------------------------------------------------------------


def effective_radius(rho: Any, r: Any) -> Any:
    """Effective radius ``R = ρ r / (ρ + r)`` [m] of a feature–pad contact; ``R = r`` if flat.

    Parameters
    ----------
    rho : float, array or CasADi
        Radius of curvature of the object's feature [m], ``> 0``; ``math.inf`` /
        ``np.inf`` for a flat edge (handled exactly, elementwise). A CasADi ``rho``
        must be finite.
    r : float, array or CasADi
        Pad radius [m], ``> 0``.

    Returns
    -------
    float, array or CasADi
        Effective radius [m]; exactly ``r`` where ``rho`` is infinite.

    Raises
    ------
    ModelError
        Numeric ``rho`` or ``r`` not ``> 0`` (``r`` also not finite), or a numpy
        array mixed with CasADi.

    See Also
    --------
    effective_radius_from_curvature : the smooth form used in NLPs.
    """
    owner = "effective_radius"
    sym, (rho, r) = _inputs(owner, rho=rho, r=r)
    if not _is_casadi(rho) and np.any(~(np.asarray(rho) > 0)):
        first = np.asarray(rho)[~(np.asarray(rho) > 0)].flat[0]
        raise ModelError(f"{owner}: rho must be > 0 or inf [m], got {first!r}")
    _check_numeric(owner, "r", r, "m", strict=True)
    if _is_casadi(rho):
        return rho * r / (rho + r)
    if sym:  # numeric scalar rho, CasADi r
        return r if math.isinf(rho) else rho * r / (rho + r)
    flat = np.isinf(rho)
    finite_rho = np.where(flat, 1.0, rho)
    return _finish(np.where(flat, r, finite_rho * r / (finite_rho + r)), sym, rho, r)


def effective_radius_from_curvature(kappa: Any, r: Any) -> Any:
    """Effective radius ``R = r / (1 + r κ)`` [m] from the curvature ``κ = 1/ρ``.

    Smooth in ``κ`` and exact at ``κ = 0`` (flat edge), so it is the form NLPs use.

    Parameters
    ----------
    kappa : float, array or CasADi
        Curvature of the object's feature [1/m], ``≥ 0`` (0: flat).
    r : float, array or CasADi
        Pad radius [m], ``> 0``.

    Returns
    -------
    float, array or CasADi
        Effective radius [m].

    Raises
    ------
    ModelError
        Numeric ``kappa < 0`` or ``r ≤ 0`` (or not finite).
    """
    owner = "effective_radius_from_curvature"
    sym, (kappa, r) = _inputs(owner, kappa=kappa, r=r)
    _check_numeric(owner, "kappa", kappa, "1/m", strict=False)
    _check_numeric(owner, "r", r, "m", strict=True)
    return _finish(r / (1.0 + r * kappa), sym, kappa, r)


# ---------------------------------------------------------------------------
# parameter sets from the seeds
# ---------------------------------------------------------------------------


def aluminium_6063_t5(
    mu: float = 0.3,
    b_n: float = 1.0,
    b_t: float = 0.01,
    damping: str = "linear",
    pairing: str = "elastic-rigid",
) -> HertzWalton:
    """Aluminium 6063-T5 on aluminium, seed 001's trapezoid example.

    ``G = 25.86 GPa``, ``ν = 0.33`` (seed 001 §V); damping ``b_n = 1``,
    ``b_t = 0.01`` [N·s/m] (the seed prints both as ``∂φ^n/∂δ^n``; the second is
    read as tangential). ``μ = 0.3`` is the value seed 001 takes for "Aluminum on
    Aluminum" in its Coulomb comparison (φ < 16.7°). The seed's density,
    2.7 g/cm³, belongs to the object, not to the law. Its preload "333.615 N
    (δn = 1 µm)" needs R = 10.5 m with these constants; δn = 10 µm gives
    R = 10.5 mm, so the printed 1 µm is probably a misprint.

    Parameters
    ----------
    mu, b_n, b_t, damping : optional
        As in :class:`HertzWalton`; defaults 0.3, 1, 0.01 [N·s/m], "linear".
    pairing : {"elastic-rigid", "identical"}, optional
        Default "elastic-rigid", the seed's constants (object and fingers are both
        aluminium, for which "identical" is the textbook Hertz pairing).

    Returns
    -------
    HertzWalton
    """
    G, nu = 25.86e9, 0.33  # [Pa], [-]
    return HertzWalton(G=G, nu=nu, mu=mu, b_n=b_n, b_t=b_t, damping=damping, pairing=pairing)


def rubber_like(
    mu: float = 0.8,
    b_n: float = 100.0,
    b_t: float = 100.0,
    damping: str = "linear",
    pairing: str = "elastic-rigid",
) -> HertzWalton:
    """A rubber-like material for seed 000's whole-arm ellipse example.

    Seed 000 calls the object "rubber like" and gives no constants; these are the
    project's assumptions: ``G = 0.5 MPa``, ``ν = 0.47``, ``μ = 0.8``,
    ``b_n = b_t = 100`` [N·s/m].

    Parameters
    ----------
    mu, b_n, b_t, damping, pairing : optional
        As in :class:`HertzWalton`; defaults 0.8, 100, 100 [N·s/m], "linear",
        "elastic-rigid".

    Returns
    -------
    HertzWalton
    """
    return HertzWalton(G=0.5e6, nu=0.47, mu=mu, b_n=b_n, b_t=b_t, damping=damping, pairing=pairing)
