"""Effective contact radius and the papers' materials (private; re-exported by
:mod:`codesign.contact`).

Import convention::

    import codesign as cds
    from codesign.contact import effective_radius, rubber_like
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from codesign.contact._base import _check_numeric, _finish, _inputs, _is_casadi
from codesign.contact._laws import HertzWalton
from codesign.errors import ModelError

__all__ = ["aluminium_6063_t5", "effective_radius", "effective_radius_from_curvature",
           "rubber_like"]  # fmt: skip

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
# parameter sets from the papers
# ---------------------------------------------------------------------------


def aluminium_6063_t5(
    mu: float = 0.3,
    b_n: float = 1.0,
    b_t: float = 0.01,
    damping: str = "linear",
    pairing: str = "elastic-rigid",
) -> HertzWalton:
    """Aluminium 6063-T5 on aluminium, the natural-compliance paper's trapezoid example.

    ``G = 25.86 GPa``, ``ν = 0.33`` (the natural-compliance paper §V); damping ``b_n = 1``,
    ``b_t = 0.01`` [N·s/m] (the paper prints both as ``∂φ^n/∂δ^n``; the second is
    read as tangential). ``μ = 0.3`` is the value the natural-compliance paper takes for "Aluminum
    on Aluminum" in its Coulomb comparison (φ < 16.7°). The paper's density,
    2.7 g/cm³, belongs to the object, not to the law. Its preload "333.615 N
    (δn = 1 µm)" needs R = 10.5 m with these constants; δn = 10 µm gives
    R = 10.5 mm, so the printed 1 µm is probably a misprint.

    Parameters
    ----------
    mu, b_n, b_t, damping : optional
        As in :class:`HertzWalton`; defaults 0.3, 1, 0.01 [N·s/m], "linear".
    pairing : {"elastic-rigid", "identical"}, optional
        Default "elastic-rigid", the paper's constants (object and fingers are both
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
    """A rubber-like material for the whole-arm paper's ellipse example.

    The whole-arm paper calls the object "rubber like" and gives no constants; these are the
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
