"""``make demo``: a report computed by the numerical core of codesign.

Run as ``python -m codesign.app.demo``. It prints, each computed now by the library
(nothing is hard-coded):

1. the Hertz–Walton contact stiffness matrix of an aluminium contact (natural-compliance
   paper) and its check against central finite differences of the force laws;
2. Prop. III.2's and the friction bounds on the loading slope for the papers'
   materials;
3. the stability criterion against exact eigenvalues on sample systems,
   including the counterexample to the natural-compliance paper's misprinted ``γ < √(αβ)``;
4. the whole-arm paper's grasp of the ellipse: a grasp found by the co-design
   NLP, its linearisation by automatic differentiation, and a nonlinear
   simulation from a 1 % perturbation.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import math
import sys
import time

import numpy as np

import gripper_topologies
from codesign import __version__
from codesign.contact import HertzWalton, aluminium_6063_t5, rubber_like
from codesign.model import ContactGeometry, GraspModel
from codesign.nlp import Combination, GraspProblem, NLPOptions, build_nlp
from codesign.objects import Ellipse
from codesign.stability import Simulator, criterion, decay_rate

__all__ = ["main"]


def _section(title: str) -> None:
    print(f"\n== {title} " + "=" * max(0, 70 - len(title)))


def _stiffness_report() -> None:
    _section("1. Contact stiffness (Prop. III.1), the natural-compliance paper's fingertip")
    law = aluminium_6063_t5()
    R, dn, c = 0.01, 1e-6, 0.2  # [m], [m], [-]
    K = law.stiffness(R, dn, c)
    h = 1e-4 * dn
    fd = np.array(
        [
            [
                (law.tangential_force(R, dn, c * dn + h) - law.tangential_force(R, dn, c * dn - h))
                / (2 * h),
                (law.tangential_force(R, dn + h, c * dn) - law.tangential_force(R, dn - h, c * dn))
                / (2 * h),
            ],
            [0.0, (law.normal_force(R, dn + h) - law.normal_force(R, dn - h)) / (2 * h)],
        ]
    )
    print(f"G = {law.G:.4g} Pa, nu = {law.nu}, R = {R} m, dn = {dn} m, c = {c}")
    print("K [N/m], rows (f_t, f_n), columns (dt, dn):")
    for row in K:
        print("   " + "  ".join(f"{v:14.6e}" for v in row))
    rel = np.max(np.abs(K - fd)) / np.max(np.abs(K))
    print(f"central finite differences agree to {rel:.1e} (relative); K is asymmetric:"
          f" K[0,1] = {K[0, 1]:.4e}, K[1,0] = {K[1, 0]:.1f}")  # fmt: skip


def _bounds_report() -> None:
    _section("2. Loading-slope bounds: friction (Walton) and (K)_s > 0 (Prop. III.2)")
    print(f"{'material':34s} {'nu':>5s} {'mu':>5s} {'|c| friction':>13s} {'deg':>6s}"
          f" {'|c| PD':>8s} {'deg':>6s}")  # fmt: skip
    laws = {
        "aluminium 6063-T5 (the natural-compliance paper)": aluminium_6063_t5(),
        "rubber-like (whole-arm study)": rubber_like(),
        "nu = 0.5, mu = 1": HertzWalton(G=1e6, nu=0.5, mu=1.0),
        "nu = 0, mu = 1": HertzWalton(G=1e6, nu=0.0, mu=1.0),
    }
    for name, law in laws.items():
        cf, cp = law.slope_bound(), law.pd_slope_bound()
        deg_f, deg_p = math.degrees(math.atan(cf)), math.degrees(math.atan(cp))
        print(f"{name:34s} {law.nu:5.2f} {law.mu:5.2f} {cf:13.4f} {deg_f:6.1f}"
              f" {cp:8.4f} {deg_p:6.1f}")  # fmt: skip
    law = aluminium_6063_t5()
    phi = math.degrees(math.atan(law.force_ratio(law.slope_bound())))
    print(f"at the friction bound the force makes {phi:.1f} deg with the normal (mu = {law.mu})")


def _criterion_report() -> None:
    _section("3. Stability criterion vs exact eigenvalues")
    J = np.array([[0.0, -1.0], [1.0, 0.0]])
    D = np.eye(2)
    cases = {
        "symmetric": (10.0 * np.eye(2), 1.0 * np.eye(2)),
        "skew stiffness, certified": (10.0 * np.eye(2) + 1.0 * J, 1.0 * np.eye(2)),
        "skew stiffness and skew damping": (10.0 * np.eye(2) + 1.0 * J, np.eye(2) + 0.5 * J),
        "the misprinted sqrt(a*b) would pass": (100.0 * np.eye(2) + 5.0 * J, 0.3 * np.eye(2)),
    }
    print(f"{'system':34s} {'alpha':>8s} {'beta':>6s} {'gamma':>6s} {'delta':>6s} {'margin':>8s}"
          f" {'cert':>5s} {'sigma':>8s} {'g<sqrt(ab)':>10s}")  # fmt: skip
    for name, (Kp, Kd) in cases.items():
        c = criterion(D, Kp, Kd)
        s = float(decay_rate(D, Kp, Kd))
        naive = c.gamma < math.sqrt(c.alpha * c.beta)
        print(f"{name:34s} {c.alpha:8.3f} {c.beta:6.3f} {c.gamma:6.3f} {c.delta:6.3f}"
              f" {c.margin:8.3f} {bool(c.certified)!s:>5s} {s:8.4f} {naive!s:>10s}")  # fmt: skip
    print(
        "the last system is unstable (sigma < 0) although gamma < sqrt(alpha*beta):"
        " the printed form is a misprint; alpha*beta^2 - beta*gamma*delta - gamma^2 > 0 holds"
    )


def _whole_arm_report() -> int:
    _section("4. The whole-arm paper's grasp of the ellipse (a = 120, b = 80 mm)")
    law = rubber_like()
    topology = gripper_topologies.load("whole_arm_2r")
    start = time.perf_counter()
    model = GraspModel(topology, law, "scalar")
    shape = Ellipse(0.12, 0.08)
    mass = shape.mass_properties(density=950.0, thickness=0.06)
    pose = np.array([0.02, 0.17, 0.0])  # the whole-arm paper's equilibrium d*, theta0*
    boundary, outline = shape.sample(36), shape.sample(32)
    # contacts: the boundary samples nearest to the pads at the paper's joint angles
    fk = model.kinematics.forward(q_g=topology.q_nominal, dims=topology.dimension_nominal)
    pads = np.array(fk["pad_centres"]).T
    world = boundary.points - mass.centroid + pose[:2]
    idx = [int(np.argmin(np.linalg.norm(world - p, axis=1))) for p in pads]
    geometry = ContactGeometry.from_boundary(boundary, idx, mass.centroid)
    dn0 = np.array([law.penetration(0.03, 5.0, 0.0)[0]] * 2)
    problem = GraspProblem(model, f_min=1.0, f_max=50.0, gain_lower=[0, -1e4, 0, -100],
                           gain_upper=[1e4, 1e4, 100, 100], friction_margin=0.8,
                           clearance=0.01)  # fmt: skip
    combination = Combination(geometry, pose, mass.mass, mass.inertia,
                              outline.points - mass.centroid, outline.normals, dn0, np.zeros(2),
                              gravity=np.array([0.0, -9.81]))  # fmt: skip
    nlp = build_nlp(problem, NLPOptions(stability="criterion", omega0=900.0))
    built = time.perf_counter() - start
    result = nlp.solve(combination)
    print(f"model + NLP built in {built:.2f} s; IPOPT: {result.status}, {result.iterations}"
          f" iterations, {result.solve_time * 1e3:.0f} ms;"
          f" re-verified: {result.success}")  # fmt: skip
    if not result.success:
        print(f"no certified design: {result.message}")
        return 1
    names = topology.dimension_names
    print(
        "dimensions [m]: "
        + ", ".join(f"{n} = {v:.3f}" for n, v in zip(names, result.dims, strict=True))
    )
    print(f"joints [deg]: {np.degrees(result.q_g).round(2)}; gains (kps, kpas, kds, kdas):"
          f" {result.gains.round(2)}")  # fmt: skip
    print(f"contact forces f_n = {result.f_n.round(3)} N, f_t = {result.f_t.round(3)} N;"
          f" feed-forward torques {result.tau_star.round(3)} N m")  # fmt: skip
    lin = model.linearize(result.point)
    skew = np.linalg.norm(lin.Kp - lin.Kp.T) / np.linalg.norm(lin.Kp + lin.Kp.T)
    print(f"Kp by automatic differentiation: |Kp_as|/|Kp_s| = {skew:.2e} (asymmetric);"
          f" alpha = {result.alpha:.4g}, beta = {result.beta:.4g}, gamma = {result.gamma:.4g},"
          f" delta = {result.delta:.4g}")  # fmt: skip
    print(f"criterion margin m = {result.margin:.4f}, certified = {result.certified};"
          f" exact decay rate sigma = {result.decay_rate:.3f} 1/s")  # fmt: skip
    sim = Simulator(model).run(result.point, perturbation=0.01)
    print(f"nonlinear simulation from a 1 % perturbation: {sim.verdict}, fitted rate"
          f" {sim.rate:.3f} 1/s vs {sim.predicted_rate:.3f} 1/s from the eigenvalues"
          f" ({sim.t[-1]:.2f} s simulated in {sim.wall_time:.1f} s)")  # fmt: skip
    if sim.reason:
        print(f"  not a confirmation: {sim.reason}")
    return 0


def main(argv: list[str] | None = None) -> int:
    """Print the report; return 0 on success.

    ``--publish FIGURES DIR`` instead copies the demo run's headline figures from
    ``FIGURES`` to ``DIR`` (where the README shows them), with a manifest.
    """
    argv = list(sys.argv[1:] if argv is None else argv)
    if argv[:1] == ["--publish"]:
        from codesign.app.figures import publish_headline
        from codesign.errors import CodesignError

        if len(argv) != 3:
            print("usage: python -m codesign.app.demo --publish FIGURES DIR", file=sys.stderr)
            return 2
        try:
            print(f"README figures: {publish_headline(argv[1], argv[2])}")
        except CodesignError as exc:
            print(f"codesign demo: error: {exc}", file=sys.stderr)
            return 2
        return 0
    print(f"codesign {__version__} — report of the numerical core")
    _stiffness_report()
    _bounds_report()
    _criterion_report()
    status = _whole_arm_report()
    print(
        "\n(next: `codesign init whole_arm_ellipse` copies the full design study here and "
        "`codesign run whole_arm_ellipse.toml` runs it; in a source checkout it is "
        "studies/whole_arm_ellipse.toml)"
    )
    return status


if __name__ == "__main__":
    sys.exit(main())
