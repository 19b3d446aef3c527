"""Compiled NLP functions cached on disk (``codesign.nlp._compiled``, ``[solver] jit``).

The reference is CasADi's own evaluation of the same SX expressions: a compiled
solve must follow the same iterates. The cache is checked by counting compiler
runs; the NLP is small (Rosenbrock's valley with a parametric disc constraint)
so that compiling it takes a fraction of a second.
"""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

from codesign import study
from codesign.errors import ModelError, StudyError
from codesign.nlp import IterationGuard
from codesign.nlp import _compiled as compiled

OPTIONS = {"ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
           "ipopt.hessian_approximation": "limited-memory", "ipopt.tol": 1e-10}  # fmt: skip


def _rosenbrock(shift: float = 0.0) -> dict:
    x, p = ca.SX.sym("x", 2), ca.SX.sym("p", 2)
    f = (1 - x[0]) ** 2 + 100 * (x[1] - x[0] ** 2) ** 2 + shift * x[0]
    g = ca.vertcat(x[0] ** 2 + x[1] ** 2 - p[0], x[0] * p[1])  # inside a disc of radius² p0
    return {"x": x, "p": p, "f": f, "g": g}


@pytest.fixture
def cache(tmp_path, monkeypatch):
    monkeypatch.setenv("CODESIGN_CACHE_DIR", str(tmp_path / "cache"))
    runs = []
    real = compiled.subprocess.run

    def counted(*args, **kwargs):
        runs.append(args[0])
        return real(*args, **kwargs)

    monkeypatch.setattr(compiled.subprocess, "run", counted)
    return tmp_path / "cache", runs


def _solve(nlp, options=OPTIONS):
    solver = ca.nlpsol("s", "ipopt", nlp, options)
    sol = solver(x0=[-1.2, 1.0], p=[1.5, 1.0], lbg=[-np.inf, -np.inf], ubg=[0.0, 2.0])
    return solver.stats(), {k: np.asarray(v).ravel() for k, v in sol.items()}


def test_a_compiled_solve_follows_casadis_own_iterates_and_multipliers(cache):
    nlp = _rosenbrock()
    plain_stats, plain = _solve(nlp)
    fast_stats, fast = _solve(compiled.compiled_oracle(nlp, "test"))
    assert plain_stats["success"] and fast_stats["success"]
    assert fast_stats["iter_count"] == plain_stats["iter_count"]
    for key in ("x", "f", "g", "lam_g", "lam_x", "lam_p"):
        np.testing.assert_allclose(fast[key], plain[key], rtol=1e-12, atol=1e-14, err_msg=key)
    # the disc constraint is active at the optimum: its multiplier and lam_p are not 0
    assert abs(plain["lam_g"][0]) > 1e-3 and abs(plain["lam_p"][0]) > 1e-3


def test_a_library_is_compiled_once_per_nlp_structure_and_then_loaded(cache):
    folder, runs = cache
    compiled.compiled_oracle(_rosenbrock(), "test")
    compiled.compiled_oracle(_rosenbrock(), "test")  # the same structure: loaded
    assert len(runs) == 1 and len(list(folder.glob("nlp_*.so"))) == 1
    compiled.compiled_oracle(_rosenbrock(shift=1.0), "test")  # another NLP: compiled
    assert len(runs) == 2 and len(list(folder.glob("nlp_*.so"))) == 2


def test_the_iteration_guard_stops_a_compiled_solve_like_ipopts_max_iter(cache):
    nlp = _rosenbrock()
    guard = IterationGuard("guard", 2, 2, 2)
    guard.arm(5)
    stats, guarded = _solve(compiled.compiled_oracle(nlp, "test"),
                            {**OPTIONS, "iteration_callback": guard})  # fmt: skip
    limited_stats, limited = _solve(nlp, {**OPTIONS, "ipopt.max_iter": 5})
    assert stats["iter_count"] == limited_stats["iter_count"] == 5
    np.testing.assert_allclose(guarded["x"], limited["x"], rtol=1e-12)


def test_a_missing_compiler_is_a_clear_error_in_the_nlp_and_in_the_study(cache, monkeypatch,
                                                                        tmp_path):  # fmt: skip

    monkeypatch.setenv("CC", "no-such-cc-9f3e")
    with pytest.raises(ModelError, match=r"no C compiler 'no-such-cc-9f3e'.*jit = false"):
        compiled.compiled_oracle(_rosenbrock(), "test")
    source = Path(__file__).resolve().parents[1] / "studies" / "whole_arm_ellipse.toml"
    path = tmp_path / "jit.toml"
    path.write_text(source.read_text().replace("[solver]\n", "[solver]\njit = true\n", 1))
    with pytest.raises(StudyError, match=r"solver\.jit.*no C compiler"):
        study.load(path)


def test_a_compile_error_names_the_nlp_and_gives_the_compilers_message(cache, monkeypatch):
    monkeypatch.setattr(compiled, "COMPILE_FLAGS", ("-O1", "-fPIC", "-shared", "-no-such-flag"))
    with pytest.raises(ModelError, match="compiling the test NLP failed"):
        compiled.compiled_oracle(_rosenbrock(), "test")


@pytest.mark.slow
def test_the_co_design_nlp_and_its_warm_solver_compiled_solve_as_they_do_uncompiled(
    cache, monkeypatch
):
    from dataclasses import replace

    from problems import whole_arm_ellipse

    from codesign.nlp import NLPOptions, WarmSolver, build_nlp

    monkeypatch.setattr(compiled, "COMPILE_FLAGS", ("-O0", "-fPIC", "-shared"))  # fast to build
    _, problem, comb = whole_arm_ellipse()
    options = NLPOptions(stability="none", ipopt=(("max_iter", 200),))  # the geometry screen's
    plain, fast = build_nlp(problem, options), build_nlp(problem, replace(options, jit=True))
    a, b = plain.solve(comb), fast.solve(comb)
    assert a.success and b.success and a.iterations == b.iterations
    np.testing.assert_allclose(b.verification.dims, a.verification.dims, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(b.verification.f_n, a.verification.f_n, rtol=1e-9)
    # the warm re-solve after a 0.1 mm move, compiled and not
    moved = replace(comb, pose=comb.pose + np.array([1e-4, 0.0, 0.0]))
    warm = [WarmSolver(nlp) for nlp in (plain, fast)]
    first = [w.solve(comb) for w in warm]
    again = [w.resolve(moved, f) for w, f in zip(warm, first, strict=True)]
    assert all(r.result.success for r in again)
    assert again[0].result.iterations == again[1].result.iterations
    np.testing.assert_allclose(again[1].result.verification.q_g, again[0].result.verification.q_g,
                               rtol=1e-9, atol=1e-12)  # fmt: skip
