"""Contact laws: normal and tangential force of one compliant frictional contact.

A contact law maps the normal overlap (penetration) ``dn`` [m] and the tangential
displacement ``dt`` [m] of one contact, and their rates, to the normal force
``f_n`` [N] and the tangential force ``f_t`` [N] (docs/theory/contact.rst). Every law offers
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

- :class:`HertzWalton`: Hertz normal law and Walton's tangential law (the natural-compliance paper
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

from codesign.contact._base import DAMPING_MODES, PAIRINGS, ContactLaw
from codesign.contact._geometry import (
    aluminium_6063_t5,
    effective_radius,
    effective_radius_from_curvature,
    rubber_like,
)
from codesign.contact._laws import HertzCoulomb, HertzWalton, LinearSpring

__all__ = [
    "DAMPING_MODES",
    "PAIRINGS",
    "ContactLaw",
    "HertzCoulomb",
    "HertzWalton",
    "LinearSpring",
    "aluminium_6063_t5",
    "effective_radius",
    "effective_radius_from_curvature",
    "rubber_like",
]
