"""Contact force distribution, pre-selection, contact loading and classical grasp quality.

Step 2 of Algorithm 6.1 (docs/theory/codesign.rst) and Riedel et al.'s (2010) pre-selection, with
the conventions of :mod:`codesign.model`: contact ``i`` sits at the object point
``p_i`` (body frame, origin at the centre of mass) with the OUTWARD unit normal
``ν_i``; the force on the object is ``F_i = f_n n_i + f_t t_i`` with
``n_i = −ν_i`` (into the object) and ``t_i = Ĵ n_i``, ``Ĵ = [[0, −1], [1, 0]]``.
Equilibrium: ``Σ F_i + F_ext = 0`` and ``Σ p_i × F_i + M_ext = 0`` (planar
cross ``a × b = a_x b_y − a_y b_x``). The external wrench ``(F_ext, M_ext)``
[N, N, N·m] is given in the body frame and includes gravity when the caller adds
it (:func:`gravity_wrench`).

- :func:`distribute_forces` / :func:`distribute_forces_batch`: ``min Σ|F_i|²``
  s.t. balance, ``|f_t| ≤ μ_eff f_n``, ``f_n ≥ f_min``, ``|F_i| ≤ f_max`` (exact;
  in closed form for two contacts).
- :func:`preselect`: cheap necessary test of equilibrium within the friction cones.
- :func:`contact_loading`: penetrations by the inverse law, pad centres and the
  straight approach path of each pad (Walton's linear loading ``δt = c δn``).
- :func:`force_closure`, :func:`two_contact_force_closure`, :func:`ferrari_canny`,
  :func:`grasp_quality`: classical quality, comparable with GraspIt!/Dex-Net.
- :func:`friction_cone`: the co-design NLP's friction cone as a force ratio (the one
  definition every stage uses);
- :func:`friction_limit`: the effective friction coefficient ``μ_eff``.

Import convention::

    import codesign as cds
    from codesign.forces import distribute_forces, friction_limit

    mu_eff = friction_limit(law).mu_eff
    result = distribute_forces(points, normals, wrench, mu_eff, f_min=0.5, f_max=50.0)
"""

from codesign.forces._distribution import (
    distribute_forces,
    distribute_forces_batch,
    friction_cone,
    friction_limit,
    gravity_wrench,
    preselect,
)
from codesign.forces._quality import (
    contact_loading,
    ferrari_canny,
    force_closure,
    grasp_quality,
    primitive_wrenches,
    two_contact_force_closure,
)
from codesign.forces._types import REASON_CONES as REASON_CONES
from codesign.forces._types import REASON_FEASIBLE as REASON_FEASIBLE
from codesign.forces._types import REASON_FMAX as REASON_FMAX
from codesign.forces._types import REASON_FMIN_FMAX as REASON_FMIN_FMAX
from codesign.forces._types import (
    ContactLoading,
    ForceBatch,
    ForceDistribution,
    FrictionLimit,
    GraspQuality,
    Preselection,
)

__all__ = [
    "ContactLoading",
    "ForceBatch",
    "ForceDistribution",
    "FrictionLimit",
    "GraspQuality",
    "Preselection",
    "contact_loading",
    "distribute_forces",
    "distribute_forces_batch",
    "ferrari_canny",
    "force_closure",
    "friction_cone",
    "friction_limit",
    "grasp_quality",
    "gravity_wrench",
    "preselect",
    "primitive_wrenches",
    "two_contact_force_closure",
]
