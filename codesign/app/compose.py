"""A study as the library's specs: the one place that turns ``[tables]`` into inputs.

Every verb that needs the library's description of a study — ``run`` (Algorithm
6.1), ``plan`` (Algorithm 6.2), ``map --axes s1,s2`` — asks this module, so the
study is composed once and in one way:

- :func:`scenarios`: one :class:`~codesign.scenario.ObjectScenario` per
  ``[[object]]``, with the study's loads;
- :func:`gain_bounds`: the ``[control]`` limits through the controller's own
  gain-name grammar (:meth:`codesign.model.Controller.gain_bounds`);
- :func:`nlp_options`: :class:`~codesign.nlp.NLPOptions` (``omega0`` left out
  of the study → the NLP's documented default; the margin floor is the NLP's);
- :func:`solve_policy`: :class:`~codesign.nlp.SolvePolicy` (``[solver]``'s
  attempts, retries, screen and stall rule);
- :func:`synthesis_spec` and :func:`plan_options`.

Import convention::

    import codesign as cds
    spec = cds.app.compose.synthesis_spec(cds.study.load("studies/whole_arm_ellipse.toml"))
"""

from __future__ import annotations

import numpy as np

from codesign.model import Controller
from codesign.nlp import NLPOptions, SolvePolicy
from codesign.planning import PlanOptions
from codesign.scenario import ObjectScenario
from codesign.synthesis import SynthesisSpec

__all__ = ["gain_bounds", "nlp_options", "plan_options", "scenarios", "synthesis_spec"]


def gain_bounds(study) -> tuple[np.ndarray, np.ndarray]:
    """Lower and upper bounds of the study's gains vector (``[control]`` limits).

    Returns
    -------
    lower, upper : ndarray (n_gains,)
        In the order of :attr:`codesign.model.Controller.gain_names` [gain units].
    """
    control = study.control
    controller = Controller(control.structure, study.topology.n_joints)
    return controller.gain_bounds(
        kp_min=control.kp_min, kp_max=control.kp_max, kd_min=control.kd_min,
        kd_max=control.kd_max, kpas_max=control.kpas_max, kdas_max=control.kdas_max,
    )  # fmt: skip


def scenarios(study) -> tuple[ObjectScenario, ...]:
    """One :class:`~codesign.scenario.ObjectScenario` per object of the study, with its loads."""
    loads = study.loads
    wrench = np.array([loads.force[0], loads.force[1], loads.moment], dtype=float)
    gravity = np.asarray(loads.gravity_vector, dtype=float)
    out = []
    for obj in study.objects:
        props = obj.mass_properties()
        out.append(ObjectScenario(obj.name, obj.build_shape(), np.asarray(obj.pose, dtype=float),
                                  props.mass, props.inertia, props.centroid, wrench,
                                  gravity))  # fmt: skip
    return tuple(out)


def solve_policy(study) -> SolvePolicy:
    """The attempt policy of each (combination, cell) pair: ``[solver]``'s policy keys."""
    solver = study.solver
    return SolvePolicy(max_iter=solver.attempts, retry_on=solver.retry_on, screen=solver.screen,
                       screen_iter=solver.screen_iter, confirm_below=solver.confirm_below,
                       confirm_iter=solver.confirm_iter, screen_union=solver.screen_union,
                       stall_window=solver.stall_window,
                       stall_factor=solver.stall_factor,
                       extend_to=solver.extend_to)  # fmt: skip


def nlp_options(study) -> NLPOptions:
    """The co-design NLP's options: ``[control]`` stability and ``[solver]`` IPOPT options.

    IPOPT's ``max_iter`` is the largest attempt's (or the screen's) limit unless the
    study sets ``"ipopt.max_iter"``, which then caps every attempt.
    """
    control = study.control
    ipopt = {
        key.removeprefix("ipopt."): value
        for key, value in study.solver.nlpsol_options().items()
        if key.startswith("ipopt.")
    }
    policy = solve_policy(study)
    ipopt.setdefault("max_iter", policy.iteration_limit)
    ipopt = tuple(ipopt.items())
    extra = {} if control.omega0 is None else {"omega0": control.omega0}
    return NLPOptions(stability=control.stability, margin_min=control.margin_min,
                      sigma_min=control.sigma_min, ipopt=ipopt, jit=study.solver.jit,
                      **extra)  # fmt: skip


def synthesis_spec(study) -> SynthesisSpec:
    """The :class:`~codesign.synthesis.SynthesisSpec` of a validated study."""
    contact, search, gripper = study.contact, study.search, study.gripper
    lower, upper = gain_bounds(study)
    dims = gripper.dimensions
    return SynthesisSpec(
        topology=study.topology,
        contact_law=contact.build_law(),
        scenarios=scenarios(study),
        f_min=contact.f_min,
        f_max=contact.f_max,
        gain_lower=tuple(lower),
        gain_upper=tuple(upper),
        controller=study.control.structure,
        friction_margin=contact.friction_margin,
        torque_limits=tuple(gripper.torque_limits) if gripper.torque_limits else None,
        clearance=gripper.clearance,
        options=nlp_options(study),
        policy=solve_policy(study),
        dims_lower=tuple(d.lower for d in dims),
        dims_upper=tuple(d.upper for d in dims),
        cells=tuple(d.cells for d in dims),
        samples=search.samples,
        preselect=search.preselect,
        refine_per_object=search.refine_per_object,
        chunk_size=study.output.chunk_size,
        placement=gripper.placement,
        simulate=False,  # the runner simulates each stored design itself (full trajectory)
    )


def plan_options(study) -> PlanOptions:
    """Algorithm 6.2's options from the study's ``[search]`` table, and ``[solver]``'s
    attempt policy (the one the synthesis solves under)."""
    search = study.search
    return PlanOptions(samples=search.samples, mode=search.mode, preselect=search.preselect,
                       first_feasible=search.first_feasible, multistart=search.multistart,
                       policy=solve_policy(study))  # fmt: skip
