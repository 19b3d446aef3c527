"""Stability of the linearised grasp: criterion, eigenvalues, Lyapunov and NLP encodings.

The linearised grasp dynamics ``D q'' + Kd q' + Kp q = 0`` (docs/theory/dynamics.rst) with a
symmetric positive definite inertia ``D`` [kg, kg·m²], an asymmetric stiffness
``Kp`` [N/m, N·m/rad] and a damping ``Kd`` [N·s/m, N·m·s/rad] (symmetric plus the
controller's skew part) is checked here in three independent ways (docs/theory/stability.rst):

- :func:`criterion`: the sufficient criterion of the whole-arm and multi-contact papers in
  the corrected form ``α β² − β γ δ − γ² > 0`` with its dimensionless margin
  (the natural-compliance paper's printed ``γ < √(αβ)`` is a misprint and is *not* used);
- :func:`state_matrix` and :func:`decay_rate`: the ground truth, the eigenvalues
  of ``A = [[0, I], [−D⁻¹Kp, −D⁻¹Kd]]``; :func:`stability_verdict` encloses the
  exact decay rate despite rounding (Bauer–Fike with an a-posteriori residual);
- :func:`lyapunov_certificate`: a numeric Lyapunov certificate of a decay rate;
- :class:`Simulator`: the nonlinear time simulation from a perturbed equilibrium
  (separation and slip included), the check beyond the linearisation.

All three are vectorised over any leading axes of stacked ``(..., n, n)``
matrices (the Lyapunov check takes one system). Float64 verdicts account for
rounding: ``Criterion.certified`` holds only if the criterion holds for the
exact ``α, β, γ, δ`` of the given matrices within rigorous rounding bounds, and
``Criterion.verdict`` is "certified", "indeterminate" (float64 cannot tell) or
"not certified"; :class:`StabilityVerdict` says "stable", "indeterminate" or
"unstable" in the same sense. For the co-design NLPs the module
also provides smooth CasADi encodings, each returned as a :class:`ConstraintBlock`
(its own decision variables, bounds, initial guess and constraints) that a
builder concatenates with :meth:`ConstraintBlock.concat` and hands to
``ca.nlpsol``:

- :func:`psd_cholesky`: ``X ⪰ 0`` as ``X = L Lᵀ`` with a lower-triangular slack;
- :func:`criterion_constraints`: the criterion, non-dimensional (:class:`CriterionBlock`);
- :func:`lyapunov_constraints`: the exact mode, a Lyapunov certificate of a decay
  rate ``σ`` in descriptor form (:class:`LyapunovBlock`).

Import convention::

    import codesign as cds
    from codesign.stability import criterion, decay_rate, stability_verdict

    c = criterion(D, Kp, Kd)         # c.alpha, c.beta, c.gamma, c.delta, c.margin, c.certified
    c.verdict                        # "certified", "indeterminate" or "not certified"
    sigma = decay_rate(D, Kp, Kd)    # [1/s], > 0 iff asymptotically stable (float64 estimate)
    v = stability_verdict(D, Kp, Kd) # v.verdict: "stable", "indeterminate" or "unstable"
    rec = StabilityRecord.of(c, sigma)  # the record a solution, a design and a map compose
"""

from codesign.stability._blocks import ConstraintBlock, psd_cholesky
from codesign.stability._criterion import Criterion, criterion
from codesign.stability._eigen import StabilityVerdict, decay_rate, stability_verdict, state_matrix
from codesign.stability._lyapeq import LyapunovEquationBlock, lyapunov_equation_constraints
from codesign.stability._lyapunov import LyapunovCertificate, lyapunov_certificate
from codesign.stability._nlp import (
    CriterionBlock,
    LyapunovBlock,
    criterion_constraints,
    lyapunov_constraints,
)
from codesign.stability._record import StabilityRecord
from codesign.stability._simulate import (
    MAX_STEPS,
    METHODS,
    VERDICTS,
    SimulationResult,
    Simulator,
    fit_exponential_rate,
)

__all__ = [
    "MAX_STEPS",
    "METHODS",
    "VERDICTS",
    "ConstraintBlock",
    "Criterion",
    "CriterionBlock",
    "LyapunovBlock",
    "LyapunovCertificate",
    "LyapunovEquationBlock",
    "SimulationResult",
    "Simulator",
    "StabilityRecord",
    "StabilityVerdict",
    "criterion",
    "criterion_constraints",
    "decay_rate",
    "fit_exponential_rate",
    "lyapunov_certificate",
    "lyapunov_constraints",
    "lyapunov_equation_constraints",
    "psd_cholesky",
    "stability_verdict",
    "state_matrix",
]
