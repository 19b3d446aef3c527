"""The contact laws :class:`HertzWalton`, :class:`LinearSpring` and :class:`HertzCoulomb`
(private; re-exported by :mod:`codesign.contact`).

Import convention::

    import codesign as cds
    from codesign.contact import HertzWalton
"""

from __future__ import annotations

import dataclasses
import math
from typing import Any

from codesign.contact._base import (
    ContactLaw,
    _check_numeric,
    _check_state,
    _finish,
    _Hertz,
    _inputs,
    _matrix2,
    _need,
    _sqrt,
    _validate,
)

__all__ = ["HertzCoulomb", "HertzWalton", "LinearSpring"]

# ---------------------------------------------------------------------------
# the laws
# ---------------------------------------------------------------------------


@dataclasses.dataclass(frozen=True)
class HertzWalton(_Hertz):
    r"""Hertz normal law with Walton's tangential law (the natural-compliance paper eqs. 1, 3;
    docs/theory/contact.rst).

    .. math::

        f_n = k_n \delta_n^{3/2} + b_n w \dot\delta_n, \qquad
        f_t = k_t \sqrt{\delta_n}\,\delta_t + b_t w \dot\delta_t,

        k_n = \frac{8 G \sqrt{R}}{3 (1 - \nu)}, \qquad
        k_t = \frac{16 G \sqrt{R}}{3 (2 - \nu)},

    with ``w = 1`` (``damping="linear"``) or ``w = δn`` (``"scaled"``, the multi-contact paper).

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
        ``"elastic-rigid"``: the papers' constants (an elastic body pressed by a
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
