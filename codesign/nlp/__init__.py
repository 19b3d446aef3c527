"""The co-design NLP: gripper dimensions, configuration and PD gains for one grasp.

docs/theory/stability.rst and docs/theory/codesign.rst (step 3 of Algorithm 6.1). For one
combination of contact points on the object, IPOPT searches over the gripper's design dimensions,
its joint configuration ``q_g``, the controller gains and the contact penetrations ``δn``
and loading slopes ``c`` so that the pads sit where the contact model puts them,
the object is in equilibrium, the contacts are inside their friction cones and
force bounds, the feed-forward torques are within the actuator limits, no link
crosses the object, and the linearised grasp is stable — by the papers' criterion
(``stability="criterion"``) or by a Lyapunov certificate of a decay rate
(``stability="exact"``).

The NLP is built **once** per (model, options). Everything that changes between
combinations — contact geometry, object pose and mass, loads, the object outline
for the clearance test — is a parameter; dimension cells, fixed dimensions
(Algorithm 6.2), fixed gains and the staged mode (penetrations fixed by the force
stage) are variable bounds given at solve time. A changed pose or load of the
same combination is re-solved warm from the previous primal–dual solution
(:class:`WarmSolver`, IPOPT's warm-start options). Every success is re-verified
numerically from the model (equilibrium residual, eigenvalues of A, the numeric
criterion), never from the NLP's own expressions.

Import convention::

    import codesign as cds
    nlp = cds.nlp.build_nlp(problem, cds.nlp.NLPOptions())
    result = nlp.solve(combination, cell_lower, cell_upper)
"""

from __future__ import annotations

from codesign.nlp._attempts import PolicyOutcome, solve_with_policy
from codesign.nlp._codesign import (
    CodesignNLP,
    ContactSymbols,
    SolverInputs,
    VariableLayout,
    build_nlp,
)
from codesign.nlp._compiled import compiler as jit_compiler
from codesign.nlp._contact_search import (
    ContactPatch,
    ContactSearchNLP,
    ContactSearchResult,
    hermite_curve,
)
from codesign.nlp._gains import GainsNLP, GainsResult
from codesign.nlp._policy import (
    STATUS_INFEASIBLE,
    STATUS_ITERATION_LIMIT,
    STATUS_SCREENED,
    STATUS_STALLED,
    IterationGuard,
    SolvePolicy,
    raise_on_stop_request,
    screen_is_final,
    screen_rejection,
)
from codesign.nlp._problem import (
    DEFAULT_OMEGA0,
    MARGIN_FLOOR,
    OBJECTIVES,
    STABILITY_MODES,
    CodesignResult,
    Combination,
    GraspProblem,
    NLPOptions,
    Verification,
    estimate_omega0,
    verify,
)
from codesign.nlp._warm import (
    WARM_START_CASADI,
    WARM_START_IPOPT,
    PrimalDual,
    WarmSolve,
    WarmSolver,
    warm_solver,
)

__all__ = [
    "DEFAULT_OMEGA0",
    "MARGIN_FLOOR",
    "OBJECTIVES",
    "STABILITY_MODES",
    "STATUS_INFEASIBLE",
    "STATUS_ITERATION_LIMIT",
    "STATUS_SCREENED",
    "STATUS_STALLED",
    "WARM_START_CASADI",
    "WARM_START_IPOPT",
    "CodesignNLP",
    "CodesignResult",
    "Combination",
    "ContactPatch",
    "ContactSearchNLP",
    "ContactSearchResult",
    "ContactSymbols",
    "GainsNLP",
    "GainsResult",
    "GraspProblem",
    "IterationGuard",
    "NLPOptions",
    "PolicyOutcome",
    "PrimalDual",
    "SolvePolicy",
    "SolverInputs",
    "VariableLayout",
    "Verification",
    "WarmSolve",
    "WarmSolver",
    "build_nlp",
    "estimate_omega0",
    "hermite_curve",
    "jit_compiler",
    "raise_on_stop_request",
    "screen_is_final",
    "screen_rejection",
    "solve_with_policy",
    "verify",
    "warm_solver",
]
