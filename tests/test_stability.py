"""Tests of codesign.stability: every claim is checked against something independent.

References used: eigenvalues of the state matrix (``np.linalg.eigvals``), roots of
complex quadratics (``np.roots``), closed forms of damped oscillators and of a
circulatory system's flutter, the ``D^-1/2`` definition through
``scipy.linalg.sqrtm``, 50-digit mpmath evaluations of α, β, γ, δ and of the
eigenvalues (for the rounding-sound verdicts on ill-conditioned systems), and
bisection on the numeric criterion for the NLP encodings.
"""

from __future__ import annotations

import casadi as ca
import mpmath
import numpy as np
import pytest
import scipy.linalg
from hypothesis import given, settings
from hypothesis import strategies as st

from codesign.errors import ModelError
from codesign.stability import (
    ConstraintBlock,
    criterion,
    criterion_constraints,
    decay_rate,
    lyapunov_certificate,
    lyapunov_constraints,
    psd_cholesky,
    stability_verdict,
    state_matrix,
)

J = np.array([[0.0, -1.0], [1.0, 0.0]])
IPOPT_QUIET = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes"}


# ---- helpers -------------------------------------------------------------------


def random_spd(rng: np.random.Generator, n: int, scales: np.ndarray | None = None) -> np.ndarray:
    """A random SPD matrix, optionally congruence-scaled by ``diag(scales)``."""
    A = rng.standard_normal((n, n))
    S = A @ A.T / n + 0.05 * np.eye(n)
    if scales is not None:
        S = scales[:, None] * S * scales[None, :]
    return 0.5 * (S + S.T)


def random_skew(rng: np.random.Generator, n: int) -> np.ndarray:
    A = rng.standard_normal((n, n))
    return 0.5 * (A - A.T)


def max_real_eig(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray) -> float:
    """Independent ground truth: max Re λ of [[0, I], [−D⁻¹Kp, −D⁻¹Kd]] by plain solves."""
    n = D.shape[0]
    A = np.block(
        [[np.zeros((n, n)), np.eye(n)], [-np.linalg.solve(D, Kp), -np.linalg.solve(D, Kd)]]
    )
    return float(np.max(np.linalg.eigvals(A).real))


def reference_criterion(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray) -> tuple[float, ...]:
    """α, β, γ, δ by the D^-1/2 definition (scipy.linalg.sqrtm), one system."""
    R = np.linalg.inv(np.real(scipy.linalg.sqrtm(D)))
    R = 0.5 * (R + R.T)

    def norm(X: np.ndarray) -> np.ndarray:
        return R @ X @ R

    alpha = np.linalg.eigvalsh(norm(0.5 * (Kp + Kp.T)))[0]
    beta = np.linalg.eigvalsh(norm(0.5 * (Kd + Kd.T)))[0]
    gamma = np.linalg.norm(norm(0.5 * (Kp - Kp.T)), 2)
    delta = np.linalg.norm(norm(0.5 * (Kd - Kd.T)), 2)
    return alpha, beta, gamma, delta


def skew_scale_for_margin(alpha: float, beta: float, gamma: float, delta: float, m: float) -> float:
    """Factor t on Kp's skew part that gives margin m: t²γ² + tβγδ − (1 − m)αβ² = 0."""
    b, c = beta * gamma * delta, (1.0 - m) * alpha * beta**2
    return 2.0 * c / (b + np.sqrt(b * b + 4.0 * gamma**2 * c))  # the root without cancellation


def exact_family(alpha: float, beta: float, gamma: float, delta: float, L: np.ndarray):
    """n = 2 system on which the criterion is exact, congruence-transformed by L.

    With D = I, Kp = αI + γJ, Kd = βI − δJ the modes (1, ∓i) give
    λ² + (β ∓ iδ)λ + (α ± iγ) = 0, whose lemma condition is the criterion itself.
    """
    return (
        L @ L.T,
        L @ (alpha * np.eye(2) + gamma * J) @ L.T,
        L @ (beta * np.eye(2) - delta * J) @ L.T,
    )


MP_DIGITS = 50


def mp_criterion(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray) -> tuple:
    """50-digit α, β, γ, δ of the given float matrices (Cholesky, inverse, eigsy)."""
    with mpmath.workdps(MP_DIGITS):
        Li = mpmath.inverse(mpmath.cholesky(mpmath.matrix(D.tolist())))

        def parts(X: np.ndarray):  # split first: a symmetric X has an exactly zero skew part
            M = mpmath.matrix(X.tolist())
            return Li * ((M + M.T) / 2) * Li.T, Li * ((M - M.T) / 2) * Li.T

        (Ps, Pa), (Qs, Qa) = parts(Kp), parts(Kd)

        def skew_norm(S):
            return mpmath.sqrt(max(0, max(mpmath.eigsy(S.T * S, eigvals_only=True))))

        return (
            min(mpmath.eigsy(Ps, eigvals_only=True)),
            min(mpmath.eigsy(Qs, eigvals_only=True)),
            skew_norm(Pa),
            skew_norm(Qa),
        )


def mp_criterion_holds(a, b, g, d) -> bool:
    return bool(a > 0 and b > 0 and a * b**2 - b * g * d - g**2 > 0)


def mp_max_real_eig(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray):
    """50-digit max Re λ of [[0, I], [−D⁻¹Kp, −D⁻¹Kd]] (mpmath.eig)."""
    n = D.shape[0]
    with mpmath.workdps(MP_DIGITS):
        lower = -(
            mpmath.inverse(mpmath.matrix(D.tolist())) * mpmath.matrix(np.hstack([Kp, Kd]).tolist())
        )
        A = mpmath.zeros(2 * n, 2 * n)
        for i in range(n):
            A[i, n + i] = 1
            for j in range(2 * n):
                A[n + i, j] = lower[i, j]
        return max(mpmath.re(x) for x in mpmath.eig(A, left=False, right=False))


def tiny_eigenvalue(rng: np.random.Generator, n: int, small: float) -> np.ndarray:
    """A unit-norm symmetric matrix with eigenvalues 1, 0.1…1 and ``small``."""
    Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
    e = np.r_[1.0, rng.uniform(0.1, 1.0, n - 2), small]
    S = (Q * e) @ Q.T
    return 0.5 * (S + S.T)


def ill_conditioned_system(
    family: str,
    seed: int,
    n: int,
    log_cond: float,
    log_scales: tuple[float, float, float],
    log_small: float,
    sign: float,
):
    """One adversarial system (D, Kp, Kd) of the named family (see the benchmark).

    ``log_cond`` is log10 κ(D); ``log_scales`` the log10 sizes of D, K̂p, K̂d;
    ``sign·10**log_small`` the small relative quantity of the family (α or β
    relative to its matrix, the skew part, or the margin of the exact family).
    """
    rng = np.random.default_rng(seed)
    Q = np.linalg.qr(rng.standard_normal((n, n)))[0]
    e = 10.0 ** (-log_cond * np.r_[0.0, rng.uniform(0, 1, n - 2), 1.0])
    D = 10.0 ** log_scales[0] * (Q * e) @ Q.T
    D = 0.5 * (D + D.T)
    L = np.linalg.cholesky(D)
    k, c = 10.0 ** log_scales[1], 10.0 ** log_scales[2]
    small = sign * 10.0**log_small
    if family == "tiny_alpha":
        Kp_hat = k * (tiny_eigenvalue(rng, n, small) + abs(small) * random_skew(rng, n))
        Kd_hat = c * (random_spd(rng, n) + rng.uniform(0, 1) * random_skew(rng, n))
    elif family == "tiny_beta":
        Kp_hat = k * (random_spd(rng, n) + 1e-2 * abs(small) * random_skew(rng, n))
        Kd_hat = c * (tiny_eigenvalue(rng, n, small) + rng.uniform(0, 1) * random_skew(rng, n))
    elif family == "boundary":  # the exact family, margin ±10**log_small
        alpha, beta = k, c
        delta = c * rng.uniform(0, 2)
        gamma = skew_scale_for_margin(alpha, beta, 1.0, delta, small)
        extra = random_spd(rng, n - 2) + 1.5 * np.eye(n - 2)
        Kp_hat = scipy.linalg.block_diag(alpha * np.eye(2) + gamma * J, alpha * extra)
        Kd_hat = scipy.linalg.block_diag(beta * np.eye(2) - delta * J, beta * extra)
    else:  # "magnitudes": generic systems with a skew part of any size
        t = 10.0 ** rng.uniform(-3, 1)
        Kp_hat = k * (random_spd(rng, n) + t * random_skew(rng, n))
        Kd_hat = c * (random_spd(rng, n) + rng.uniform(0, 2) * random_skew(rng, n))
    return D, L @ Kp_hat @ L.T, L @ Kd_hat @ L.T


ill_conditioned_systems = st.builds(
    ill_conditioned_system,
    family=st.sampled_from(["tiny_alpha", "tiny_beta", "boundary", "magnitudes"]),
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 4),
    log_cond=st.floats(0.0, 10.0),
    log_scales=st.tuples(*3 * [st.floats(-8.0, 8.0)]),
    log_small=st.floats(-18.0, -1.0),
    sign=st.sampled_from([-1.0, 1.0]),
)


def issue_example(degrees: float = 1.5):
    """The issue's system: Kp = D^½ R(θ) diag(1e8, −1e-9) Rᵀ D^½, Kd = 0.1 D."""
    D = np.array([[2.0, 0.5], [0.5, 1.0]])
    t = np.deg2rad(degrees)
    R = np.array([[np.cos(t), -np.sin(t)], [np.sin(t), np.cos(t)]])
    half = np.real(scipy.linalg.sqrtm(D))
    return D, half @ R @ np.diag([1e8, -1e-9]) @ R.T @ half, 0.1 * D


# ---- the criterion is sufficient ---------------------------------------------------


@settings(max_examples=200, deadline=None)
@given(
    seed=st.integers(0, 2**32 - 1),
    n=st.integers(2, 6),
    log_stiffness=st.floats(0.0, 8.0),
    log_damping=st.floats(-3.0, 1.0),
    target=st.one_of(
        st.floats(-2.0, 0.999),
        st.floats(-12.0, -2.0).map(lambda e: 10.0**e),
        st.none(),
    ),
    aligned=st.booleans(),
)
def test_criterion_never_certifies_an_unstable_system(
    seed: int, n: int, log_stiffness: float, log_damping: float, target: float | None, aligned: bool
) -> None:
    """Certified ⇒ every eigenvalue of A in Re < 0, over 8 decades of stiffness.

    Generic systems are random; ``aligned`` ones put the worst case of the proof
    in one mode (the exact family, hidden by a random congruence and stiffer
    extra modes), where the criterion is tight and a wrong bound shows at once.
    ``target`` steers the skew part of Kp to that margin (tiny ones included).
    """
    rng = np.random.default_rng(seed)
    k, c = 10.0**log_stiffness, 10.0**log_damping
    if aligned:
        m = rng.uniform(-2.0, 0.999) if target is None else target
        m = m if abs(m) >= 1e-3 else float(np.copysign(1e-3, m))  # resolvable by eigvals
        alpha, beta, delta = k * rng.uniform(0.5, 2), c * rng.uniform(0.5, 2), c * rng.uniform(0, 2)
        gamma = skew_scale_for_margin(alpha, beta, 1.0, delta, m)
        extra = random_spd(rng, n - 2) + 1.5 * np.eye(n - 2)
        Kp_hat = scipy.linalg.block_diag(alpha * np.eye(2) + gamma * J, alpha * extra)
        Kd_hat = scipy.linalg.block_diag(beta * np.eye(2) - delta * J, beta * extra)
        L = np.linalg.cholesky(random_spd(rng, n, scales=10.0 ** rng.uniform(-1.5, 0.5, n)))
        D, Kp, Kd = L @ L.T, L @ Kp_hat @ L.T, L @ Kd_hat @ L.T
    else:
        D = random_spd(rng, n, scales=10.0 ** rng.uniform(-1.5, 0.5, n))
        Kp_s, Kp_as = k * random_spd(rng, n), k * random_skew(rng, n)
        Kd = c * (random_spd(rng, n) + rng.uniform(0.0, 2.0) * random_skew(rng, n))
        t = 1.0
        if target is not None:  # steer the skew part of Kp so that the margin is `target`
            c0 = criterion(D, Kp_s + Kp_as, Kd)
            t = skew_scale_for_margin(c0.alpha, c0.beta, c0.gamma, c0.delta, target)
        Kp = Kp_s + t * Kp_as
        m = target
    result = criterion(D, Kp, Kd)
    if m is not None and (aligned or t > 1e-4):  # (a tinier skew part is lost in Kp_s + t·Kp_as)
        assert result.margin == pytest.approx(m, rel=1e-6, abs=1e-6)
    if result.certified:
        assert max_real_eig(D, Kp, Kd) < 0.0


@pytest.mark.parametrize("margin", [1e-2, 1e-4, 1e-6])
@pytest.mark.parametrize("n_extra", [0, 2])
def test_criterion_is_tight_on_the_exact_family_near_its_boundary(margin: float, n_extra: int):
    """Certified just inside the boundary ⇒ stable; just outside ⇒ eigenvalues unstable."""
    rng = np.random.default_rng(7)
    alpha, beta, delta = 1.0e4, 1.0, 0.5
    for m, stable in ((margin, True), (-margin, False)):
        gamma = skew_scale_for_margin(alpha, beta, 1.0, delta, m)  # γ with margin m
        L2 = np.linalg.cholesky(random_spd(rng, 2, scales=np.array([1.0, 0.1])))
        D, Kp, Kd = exact_family(alpha, beta, gamma, delta, L2)
        if n_extra:  # a well-damped, stiffer symmetric block that does not bind
            D = scipy.linalg.block_diag(D, np.diag([2.0, 0.3]))
            Kp = scipy.linalg.block_diag(Kp, 3 * alpha * np.diag([2.0, 0.3]))
            Kd = scipy.linalg.block_diag(Kd, 3 * beta * np.diag([2.0, 0.3]))
        result = criterion(D, Kp, Kd)
        np.testing.assert_allclose(
            [result.alpha, result.beta, result.gamma, result.delta],
            [alpha, beta, gamma, delta],
            rtol=1e-9,
        )
        assert result.margin == pytest.approx(m, rel=1e-6, abs=1e-12)
        assert result.certified is stable
        assert (max_real_eig(D, Kp, Kd) < 0.0) is stable


def test_complex_quadratic_lemma_matches_numpy_roots():
    """s² + (a1 + i b1)s + (a0 + i b0) is Hurwitz iff a1 > 0 and a1²a0 + a1b1b0 − b0² > 0."""
    rng = np.random.default_rng(2024)
    count = 3000
    sign = rng.choice([1.0, 1.0, 1.0, 1.0, -1.0], (2, count))  # mostly a1, a0 > 0
    a1 = sign[0] * 10.0 ** rng.uniform(-2, 1, count)
    b1 = rng.standard_normal(count) * 10.0 ** rng.uniform(-2, 1, count)
    a0 = sign[1] * 10.0 ** rng.uniform(-2, 2, count)
    b0 = rng.standard_normal(count) * 10.0 ** rng.uniform(-2, 2, count)
    lemma = (a1 > 0) & (a1**2 * a0 + a1 * b1 * b0 - b0**2 > 0)
    growth = np.array(
        [np.max(np.roots([1.0, a1[i] + 1j * b1[i], a0[i] + 1j * b0[i]]).real) for i in range(count)]
    )
    clear = np.abs(growth) > 1e-9 * (1.0 + np.abs(a1) + np.sqrt(np.abs(a0 + 1j * b0)))
    assert clear.sum() > 0.99 * count
    np.testing.assert_array_equal(lemma[clear], growth[clear] < 0)
    assert 0.15 < lemma.mean() < 0.85  # both outcomes are well represented


def test_seed001_misprinted_bound_accepts_an_unstable_system():
    """γ < √(αβ) (the natural-compliance paper as printed) holds, A has a growing mode."""
    alpha, beta, gamma = 100.0, 0.1, 2.0
    D, Kp, Kd = np.eye(2), alpha * np.eye(2) + gamma * J, beta * np.eye(2)
    assert gamma < np.sqrt(alpha * beta)  # the misprinted condition certifies it
    # closed form: the mode (1, −i) solves λ² + βλ + (α + iγ) = 0
    growth = 0.5 * (-beta + np.sqrt(complex(beta**2 - 4 * alpha, -4 * gamma)).real)
    assert growth > 0.04
    assert max_real_eig(D, Kp, Kd) == pytest.approx(growth, rel=1e-9)
    result = criterion(D, Kp, Kd)
    assert not result.certified
    assert result.margin == pytest.approx(1.0 - gamma**2 / (alpha * beta**2))


def test_without_skew_damping_criterion_is_gamma_below_sqrt_alpha_times_beta():
    """δ = 0: certified iff γ < √α·β, with α, β, γ from 50-digit arithmetic (mpmath)."""
    rng = np.random.default_rng(11)
    outcomes = set()
    for _ in range(40):
        n = int(rng.integers(2, 6))
        D = random_spd(rng, n)
        Kp_s, Kp_as = 50.0 * random_spd(rng, n), random_skew(rng, n)
        Kd = random_spd(rng, n)  # symmetric: δ = 0
        a, b, g, _ = mp_criterion(D, Kp_s + Kp_as, Kd)
        # scale the skew part so that γ/(√α·β) straddles 1 by at least 1e-3
        ratio = rng.choice([-1.0, 1.0]) * 10.0 ** rng.uniform(-3.0, -0.5) + 1.0
        Kp = Kp_s + float(ratio * mpmath.sqrt(a) * b / g) * Kp_as
        a, b, g, d = mp_criterion(D, Kp, Kd)
        assert d == 0
        result = criterion(D, Kp, Kd)
        assert result.delta == 0.0
        exact = bool(g < mpmath.sqrt(a) * b)
        assert result.certified is exact
        assert result.verdict == ("certified" if exact else "not certified")
        outcomes.add(exact)
    assert outcomes == {True, False}
    # and on the exact family the boundary γ = √α·β separates stable from unstable
    for factor, stable in ((1 - 1e-4, True), (1 + 1e-4, False)):
        D, Kp, Kd = exact_family(400.0, 0.5, factor * 20.0 * 0.5, 0.0, np.eye(2))
        assert criterion(D, Kp, Kd).certified is stable
        assert (max_real_eig(D, Kp, Kd) < 0) is stable


def test_symmetric_system_has_margin_exactly_one():
    rng = np.random.default_rng(5)
    D = np.stack([random_spd(rng, 4) for _ in range(10)])
    Kp = np.stack([random_spd(rng, 4) for _ in range(10)]) * 1e6
    Kd = np.stack([random_spd(rng, 4) for _ in range(10)]) * 1e-2
    result = criterion(D, Kp, Kd)
    np.testing.assert_array_equal(result.gamma, 0.0)
    np.testing.assert_array_equal(result.delta, 0.0)
    np.testing.assert_array_equal(result.margin, 1.0)
    assert np.all(result.certified)
    # a zero skew part is exactly zero after the split, and so is its rounding bound
    np.testing.assert_array_equal(result.gamma_error, 0.0)
    np.testing.assert_array_equal(result.delta_error, 0.0)
    np.testing.assert_array_equal(result.margin_lower, 1.0)


# ---- rounding: certificates that hold for the exact matrices ---------------------------


@settings(max_examples=150, deadline=None)
@given(system=ill_conditioned_systems)
def test_criterion_never_certifies_when_the_50_digit_criterion_fails(system):
    """On ill-conditioned families the verdict and the error bounds hold in 50 digits.

    certified ⇒ the exact criterion holds; "not certified" ⇒ it fails; and every
    exact quantity lies within its reported rounding bound of the float value.
    """
    D, Kp, Kd = system
    result = criterion(D, Kp, Kd)
    a, b, g, d = mp_criterion(D, Kp, Kd)
    exact = mp_criterion_holds(a, b, g, d)
    if result.certified:
        assert exact
    if result.verdict == "not certified":
        assert not exact
    for value, got, bound in (
        (a, result.alpha, result.alpha_error),
        (b, result.beta, result.beta_error),
        (g, result.gamma, result.gamma_error),
        (d, result.delta, result.delta_error),
    ):
        assert abs(value - mpmath.mpf(got)) <= bound
    if a > 0 and b > 0:
        margin = 1 - (g**2 + b * g * d) / (a * b**2)
        assert result.margin_lower <= margin <= result.margin_upper


def test_issue_example_is_not_certified_and_its_stability_is_indeterminate():
    """D = [[2, .5], [.5, 1]], Kp = D^½ R(1.5°) diag(1e8, −1e-9) Rᵀ D^½: unstable in 50 digits."""
    D, Kp, Kd = issue_example()
    a, *_ = mp_criterion(D, Kp, Kd)
    assert a < 0  # the exact α: not certifiable
    growth = mp_max_real_eig(D, Kp, Kd)
    assert growth > 0  # and the system is unstable, by a growth rate of ~1e-8 1/s
    result = criterion(D, Kp, Kd)
    assert not result.certified and result.verdict in ("indeterminate", "not certified")
    assert abs(a - mpmath.mpf(result.alpha)) <= result.alpha_error
    verdict = stability_verdict(D, Kp, Kd)
    assert verdict.verdict == "indeterminate" and not verdict.stable
    assert verdict.decay_rate_lower <= -growth <= verdict.decay_rate_upper


def test_rounding_that_flips_the_sign_of_alpha_never_yields_a_certificate():
    """Over rotations of the issue's example the float α̂ has either sign, the exact α < 0.

    Point values alone (α̂ > 0, α̂β̂² − β̂γ̂δ̂ − γ̂² > 0, the previous test) certify
    some of them with a margin ≈ 1; the rounding-sound verdict certifies none.
    """
    fooled = 0
    for degrees in np.arange(0.5, 5.0, 0.1):
        D, Kp, Kd = issue_example(degrees)
        result = criterion(D, Kp, Kd)
        a, *_ = mp_criterion(D, Kp, Kd)
        naive = result.alpha > 0 and result.alpha * result.beta**2 - result.gamma**2 > 0
        if a < 0:
            fooled += bool(naive)
            assert not result.certified
        assert result.verdict != "certified"
    assert fooled >= 1


@pytest.mark.parametrize("n", [3, 5])
def test_well_conditioned_grasp_like_designs_are_still_certified(n: int):
    """Masses ~0.3 kg, inertias ~1e-3 kg·m², ‖K‖ up to 1e4, margins 0.1–1: all certified.

    The rounding bounds are negligible there: the verdict agrees with the
    50-digit criterion and the bounds are within 1e-9 of the margin.
    """
    rng = np.random.default_rng(40 + n)
    for _ in range(20):
        scales = np.r_[0.3, 0.3, 1e-3, 10.0 ** rng.uniform(-4, -2, n - 3)]
        D = random_spd(rng, n, scales=np.sqrt(scales))
        Kp_s = 1e4 * random_spd(rng, n, scales=np.sqrt(scales))
        Kp_as = 1e4 * np.sqrt(scales)[:, None] * random_skew(rng, n) * np.sqrt(scales)[None, :]
        Kd = 20.0 * random_spd(rng, n, scales=np.sqrt(scales)) + 0.5 * random_skew(rng, n) * 1e-2
        c0 = criterion(D, Kp_s + Kp_as, Kd)
        m = rng.uniform(0.1, 1.0)
        Kp = Kp_s + skew_scale_for_margin(c0.alpha, c0.beta, c0.gamma, c0.delta, m) * Kp_as
        result = criterion(D, Kp, Kd)
        assert result.certified and result.verdict == "certified"
        assert result.margin == pytest.approx(m, abs=1e-6)
        assert result.margin_upper - result.margin_lower < 1e-9
        assert mp_criterion_holds(*mp_criterion(D, Kp, Kd))
        assert stability_verdict(D, Kp, Kd).stable


@pytest.mark.parametrize("n", [1, 2, 3, 4, 6])
def test_cholesky_normalisation_matches_the_inverse_square_root_definition(n: int):
    rng = np.random.default_rng(100 + n)
    for _ in range(8):
        D = random_spd(rng, n, scales=10.0 ** rng.uniform(-1, 1, n))
        Kp = 1e3 * random_spd(rng, n) + 1e2 * random_skew(rng, n)
        Kd = random_spd(rng, n) + 0.3 * random_skew(rng, n)
        result = criterion(D, Kp, Kd)
        ref = reference_criterion(D, Kp, Kd)
        np.testing.assert_allclose(
            [result.alpha, result.beta, result.gamma, result.delta], ref, rtol=1e-9, atol=1e-12
        )
        a, b, g, d = ref
        assert result.margin == pytest.approx(1 - (g**2 + b * g * d) / (a * b**2), rel=1e-8)


def test_criterion_is_batched_over_leading_axes():
    rng = np.random.default_rng(3)
    n = 4
    D = np.stack([[random_spd(rng, n) for _ in range(4)] for _ in range(3)])
    Kp = 40 * np.eye(n) + rng.standard_normal((3, 4, n, n))
    Kd = 2 * np.eye(n) + 0.3 * rng.standard_normal((3, 4, n, n))
    result = criterion(D, Kp, Kd)
    for field in (
        "alpha", "beta", "gamma", "delta", "margin", "certified", "verdict", "margin_lower",
        "margin_upper", "alpha_error", "beta_error", "gamma_error", "delta_error",
    ):  # fmt: skip
        assert np.shape(getattr(result, field)) == (3, 4)
    for i in range(3):
        for j in range(4):
            ref = reference_criterion(D[i, j], Kp[i, j], Kd[i, j])
            got = [result.alpha[i, j], result.beta[i, j], result.gamma[i, j], result.delta[i, j]]
            np.testing.assert_allclose(got, ref, rtol=1e-9)
    # one D broadcast against a batch of gains; single systems give Python scalars
    shared = criterion(D[0, 0], Kp, Kd)
    assert np.shape(shared.alpha) == (3, 4)
    np.testing.assert_allclose(
        shared.gamma[1, 2], reference_criterion(D[0, 0], Kp[1, 2], Kd[1, 2])[2]
    )
    single = criterion(D[0, 0], Kp[0, 0], Kd[0, 0])
    assert isinstance(single.alpha, float) and isinstance(single.certified, bool)
    assert isinstance(single.verdict, str) and isinstance(single.alpha_error, float)


def test_threaded_criterion_and_decay_rate_equal_the_single_threaded_ones():
    rng = np.random.default_rng(9)
    N, n = 12_000, 3
    D = np.eye(n) + 0.1 * np.einsum("bij,bkj->bik", *(2 * [rng.standard_normal((N, n, n))]))
    Kp = 10 * np.eye(n) + rng.standard_normal((N, n, n))
    Kd = np.eye(n) + 0.2 * rng.standard_normal((N, n, n))
    one, two = criterion(D, Kp, Kd, workers=1), criterion(D, Kp, Kd, workers=2)
    np.testing.assert_array_equal(one.margin, two.margin)
    np.testing.assert_array_equal(one.certified, two.certified)
    np.testing.assert_array_equal(one.verdict, two.verdict)
    np.testing.assert_array_equal(one.alpha_error, two.alpha_error)
    np.testing.assert_array_equal(decay_rate(D, Kp, Kd, workers=2), decay_rate(D, Kp, Kd))
    v1, v2 = stability_verdict(D, Kp, Kd), stability_verdict(D, Kp, Kd, workers=2)
    np.testing.assert_array_equal(v1.verdict, v2.verdict)
    np.testing.assert_array_equal(v1.eigenvalue_error, v2.eigenvalue_error)
    assert one.certified.any() and not one.certified.all()


@pytest.mark.parametrize(
    ("D", "match"),
    [
        (np.array([[1.0, 0.0], [0.0, -1e-3]]), "positive definite"),
        (np.array([[1.0, 0.5], [0.0, 1.0]]), "symmetric"),
        (np.array([[1.0, np.nan], [np.nan, 1.0]]), "finite"),
        (np.eye(3), "2x2|3x3"),
    ],
)
def test_bad_inertia_is_rejected_with_a_named_model_error(D: np.ndarray, match: str):
    Kp, Kd = np.eye(2), np.eye(2)
    for fn in (criterion, state_matrix, decay_rate, stability_verdict):
        with pytest.raises(ModelError, match=match):
            fn(D, Kp, Kd)


def test_non_spd_inertia_in_a_batch_names_its_index():
    D = np.stack([np.eye(2), np.diag([1.0, -2.0]), np.eye(2)])
    with pytest.raises(ModelError, match=r"D must be positive definite.*-2.*\(1,\)"):
        criterion(D, np.eye(2), np.eye(2))


# ---- eigenvalues ---------------------------------------------------------------------


def test_decay_rate_matches_the_damped_oscillator_closed_form():
    rng = np.random.default_rng(4)
    count = 200
    m = 10.0 ** rng.uniform(-2, 1, count)
    k = 10.0 ** rng.uniform(-1, 6, count) * rng.choice([1.0, 1.0, 1.0, -1.0], count)
    c = 10.0 ** rng.uniform(-3, 3, count)
    disc = c**2 - 4 * m * k
    with np.errstate(invalid="ignore"):
        expected = np.where(disc < 0, c / (2 * m), (c - np.sqrt(np.abs(disc))) / (2 * m))
    got = decay_rate(m[:, None, None], k[:, None, None], c[:, None, None])
    np.testing.assert_allclose(got, expected, rtol=1e-7, atol=1e-12)
    assert (got > 0).any() and (got < 0).any()  # stable and unstable oscillators
    assert decay_rate([[2.0]], [[8.0]], [[0.4]]) == pytest.approx(0.1)  # λ = −0.1 ± 1.997i


@pytest.mark.parametrize(("k", "c"), [(100.0, 0.2), (4.0e4, 3.0), (2.5, 0.5)])
def test_decay_rate_sees_flutter_of_a_circulatory_system(k: float, c: float):
    """q'' + c q' + (k I + N) q = 0 with N = ν [[0, 1], [−1, 0]] flutters at |ν| = c √k.

    I, N and the damping commute and N has the eigenvalues ±iν, so the modes obey
    λ² + cλ + k ± iν = 0: λ = (−c ± √z)/2 with z = c² − 4k ∓ 4iν (conjugate pairs,
    equal real parts), hence σ = −max Re λ = (c − Re √z)/2 with the principal root.
    With (Re √z)² = (|z| + Re z)/2 and |z|² = (c² − 4k)² + 16ν², the cancellation-free
    form is σ = 4 (c²k − ν²) / ((c² + 4k + |z|) (c + Re √z)): stable iff ν² < c²k.
    The symmetric part of Kp (k I) drops N and gives σ = c/2 for every ν (c² < 4k):
    it hides the flutter, which only the skew (circulatory) stiffness causes.
    """
    nu_star = c * np.sqrt(k)
    ratios = np.array([0.0, 0.25, 0.5, 0.9, 0.99, 1.01, 1.1, 2.0, 10.0, -0.5, -3.0])
    nu = ratios * nu_star
    z = c**2 - 4 * k - 4j * nu
    root = np.sqrt(z).real
    expected = 4 * (c**2 * k - nu**2) / ((c**2 + 4 * k + np.abs(z)) * (c + root))
    np.testing.assert_allclose(expected, (c - root) / 2, rtol=1e-11)  # the two forms agree
    N = np.array([[0.0, 1.0], [-1.0, 0.0]])
    Kp = k * np.eye(2) + nu[:, None, None] * N
    got = decay_rate(np.eye(2), Kp, c * np.eye(2))
    # float64 resolves Re λ to ~1e-15 |λ| with |λ| ≈ √k; beyond that, 1e-10 relative
    np.testing.assert_allclose(got, expected, rtol=1e-10, atol=1e-13 * np.sqrt(k))
    np.testing.assert_array_equal(got > 0, np.abs(ratios) < 1)  # changes sign at ν*
    assert abs(decay_rate(np.eye(2), k * np.eye(2) + nu_star * N, c * np.eye(2))) < 1e-12 * k
    assert got[0] == pytest.approx(c / 2, rel=1e-12)  # ν = 0: the symmetric oscillator
    assert np.all(got[1:] < c / 2 - 1e-3 * c)  # N lowers σ: sym(Kp) would not see it


@settings(max_examples=40, deadline=None)
@given(system=ill_conditioned_systems.filter(lambda s: s[0].shape[0] <= 3))
def test_stability_verdict_encloses_the_50_digit_decay_rate(system):
    """decay_rate_lower ≤ −max Re λ ≤ decay_rate_upper with λ from 50-digit eigenvalues.

    Hence "stable" ⇒ every exact eigenvalue in Re < 0, "unstable" ⇒ one in Re > 0.
    """
    D, Kp, Kd = system
    v = stability_verdict(D, Kp, Kd)
    sigma = -mp_max_real_eig(D, Kp, Kd)
    assert v.decay_rate_lower <= sigma <= v.decay_rate_upper
    if v.stable:
        assert sigma > 0
    if v.verdict == "unstable":
        assert sigma < 0


def test_stability_verdict_matches_the_damped_oscillator_closed_form():
    rng = np.random.default_rng(4)
    count = 200
    m = 10.0 ** rng.uniform(-2, 1, count)
    k = 10.0 ** rng.uniform(-1, 6, count) * rng.choice([1.0, 1.0, 1.0, -1.0], count)
    c = 10.0 ** rng.uniform(-3, 3, count) * rng.choice([1.0, 1.0, -1.0], count)
    v = stability_verdict(m[:, None, None], k[:, None, None], c[:, None, None])
    expected = np.empty(count)
    for i in range(count):  # σ = −max Re of the roots of m s² + c s + k, in 50 digits
        with mpmath.workdps(MP_DIGITS):
            mi, ki, ci = (mpmath.mpf(float(x)) for x in (m[i], k[i], c[i]))
            disc = ci**2 - 4 * mi * ki
            exact = ci / (2 * mi) if disc < 0 else (ci - mpmath.sqrt(disc)) / (2 * mi)
            assert v.decay_rate_lower[i] <= exact <= v.decay_rate_upper[i]
            expected[i] = float(exact)
    resolved = np.abs(expected) > 1e-6 * np.sqrt(np.abs(k) / m)
    np.testing.assert_array_equal(v.stable[resolved], expected[resolved] > 0)
    np.testing.assert_array_equal((v.verdict == "unstable")[resolved], expected[resolved] < 0)
    assert v.stable.any() and (v.verdict == "unstable").any()
    single = stability_verdict([[2.0]], [[8.0]], [[0.4]])  # λ = −0.1 ± 1.997i
    assert single.verdict == "stable" and isinstance(single.stable, bool)
    assert single.decay_rate_lower <= 0.1 <= single.decay_rate_upper


def test_critically_damped_system_is_stable_through_the_criterion():
    """A defective A (λ = −10, twice per mode) defeats Bauer–Fike; the criterion still certifies."""
    D, Kp, Kd = np.eye(3), 100.0 * np.eye(3), 20.0 * np.eye(3)
    v = stability_verdict(D, Kp, Kd)
    assert v.eigenvalue_error == np.inf
    assert v.verdict == "stable" and v.decay_rate_lower == 0.0
    assert v.decay_rate == pytest.approx(10.0, rel=1e-6)  # closed form: (c/2m)
    # negative critical damping: unstable, and it must not come out stable
    assert stability_verdict(D, Kp, -Kd).verdict != "stable"


def test_state_matrix_has_the_documented_blocks():
    rng = np.random.default_rng(8)
    n = 3
    D = np.stack([random_spd(rng, n) for _ in range(5)])
    Kp, Kd = rng.standard_normal((5, n, n)), rng.standard_normal((5, n, n))
    A = state_matrix(D, Kp, Kd)
    assert A.shape == (5, 2 * n, 2 * n)
    np.testing.assert_array_equal(A[:, :n, :n], 0.0)
    np.testing.assert_array_equal(A[:, :n, n:], np.broadcast_to(np.eye(n), (5, n, n)))
    np.testing.assert_allclose(D @ A[:, n:, :n], -Kp, atol=1e-12)
    np.testing.assert_allclose(D @ A[:, n:, n:], -Kd, atol=1e-12)


# ---- Lyapunov ------------------------------------------------------------------------


def _stable_system(seed: int = 21, n: int = 3):
    rng = np.random.default_rng(seed)
    D = random_spd(rng, n, scales=np.linspace(1.0, 0.3, n))
    Kp = 100 * (np.eye(n) + 0.3 * rng.standard_normal((n, n)))
    Kd = 2 * np.eye(n) + 0.5 * rng.standard_normal((n, n))
    return D, Kp, Kd


def test_lyapunov_certificate_certifies_stable_and_refuses_unstable_systems():
    D, Kp, Kd = _stable_system()
    assert max_real_eig(D, Kp, Kd) < 0
    cert = lyapunov_certificate(D, Kp, Kd)
    assert cert.certified and cert.min_eigenvalue > 0 and cert.residual < 1e-12
    A = state_matrix(D, Kp, Kd)
    np.testing.assert_allclose(A.T @ cert.P + cert.P @ A, -np.eye(2 * 3), atol=1e-9)
    # the natural-compliance paper's form
    unstable = (np.eye(2), 100.0 * np.eye(2) + 2.0 * J, 0.1 * np.eye(2))
    refused = lyapunov_certificate(*unstable)
    assert not refused.certified and refused.min_eigenvalue < 0


def test_lyapunov_certificate_brackets_the_decay_rate():
    D, Kp, Kd = _stable_system()
    sigma = -max_real_eig(D, Kp, Kd)
    assert lyapunov_certificate(D, Kp, Kd, sigma=sigma * (1 - 1e-3)).certified
    assert not lyapunov_certificate(D, Kp, Kd, sigma=sigma * (1 + 1e-3)).certified
    with pytest.raises(ValueError, match="one system"):
        lyapunov_certificate(np.stack([D, D]), Kp, Kd)


# ---- NLP building blocks -----------------------------------------------------------


def _solve(x, f, g, x0, lbx, ubx, lbg, ubg, **options):
    solver = ca.nlpsol("s", "ipopt", {"x": x, "f": f, "g": g}, {**IPOPT_QUIET, **options})
    result = solver(x0=x0, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
    return np.array(result["x"]).ravel(), solver.stats()


def _gain_problem():
    rng = np.random.default_rng(3)
    n = 3
    M = rng.standard_normal((n, n))
    D = np.diag([2.0, 0.5, 0.01]) + 0.002 * (M @ M.T)
    Kp0 = 1e4 * (np.diag([1.0, 0.3, 0.02]) + 0.002 * rng.standard_normal((n, n)))
    skew = np.array([[0.0, 1.0, 0.02], [-1.0, 0.0, 0.01], [-0.02, -0.01, 0.0]])
    Kd0 = np.diag([3.0, 1.0, 0.05]) + 0.05 * skew
    return D, Kp0, Kd0


def _bisect_least_gain(D, Kp0, Kd0, margin_min: float) -> float:
    """Least k with criterion(D, Kp0 + kI, Kd0).margin ≥ margin_min (α grows with k)."""

    def ok(k: float) -> bool:
        return criterion(D, Kp0 + k * np.eye(D.shape[0]), Kd0).margin >= margin_min

    lo, hi = 0.0, 1.0
    assert not ok(lo)
    while not ok(hi):
        hi *= 2.0
    for _ in range(100):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if ok(mid) else (mid, hi)
    return hi


@pytest.mark.parametrize("symbol", [ca.SX, ca.MX])
def test_least_symmetric_gain_from_the_criterion_nlp_matches_bisection(symbol):
    D, Kp0, Kd0 = _gain_problem()
    n, margin_min = D.shape[0], 0.2
    k_star = _bisect_least_gain(D, Kp0, Kd0, margin_min)
    k_ref = float(np.linalg.norm(Kp0))  # scale of the gain variable [N/m]
    k0 = 2.0 * k_ref
    omega0 = float(np.sqrt(criterion(D, Kp0 + k0 * np.eye(n), Kd0).alpha))
    kappa = symbol.sym("kappa")  # k = k_ref·κ
    block = criterion_constraints(
        symbol(D),
        Kp0 + k_ref * kappa * symbol.eye(n),
        Kd0,
        omega0,
        margin_min=margin_min,
        eps=1e-10,
        initial=(D, Kp0 + k0 * np.eye(n), Kd0),
    )
    assert isinstance(block.x, symbol)
    x, stats = _solve(
        ca.vertcat(kappa, block.x),
        kappa,
        block.g,
        np.r_[k0 / k_ref, block.x0],
        np.r_[0.0, block.lbx],
        np.r_[np.inf, block.ubx],
        block.lbg,
        block.ubg,
        **{"ipopt.tol": 1e-12},
    )
    assert stats["success"], stats["return_status"]
    k_nlp = k_ref * x[0]
    assert k_nlp == pytest.approx(k_star, rel=1e-6)
    # the block's variables are the normalised criterion quantities at the optimum
    ref = criterion(D, Kp0 + k_nlp * np.eye(n), Kd0)
    xb = x[1:]
    assert block.value(xb, "criterion.alpha_hat") == pytest.approx(ref.alpha / omega0**2, rel=1e-6)
    assert block.value(xb, "criterion.beta_hat") == pytest.approx(ref.beta / omega0, rel=1e-6)
    g_hat = block.value(xb, "criterion.g_hat")
    assert g_hat * block.value(xb, "criterion.beta_hat") == pytest.approx(
        ref.gamma / omega0**2, rel=1e-6
    )
    margin = ca.Function("margin", [block.x], [block.margin], ["x"], ["margin"])
    assert float(margin(xb)) == pytest.approx(margin_min, abs=1e-6)


def test_lyapunov_nlp_max_decay_rate_approaches_the_exact_one_from_below():
    rng = np.random.default_rng(1035)
    n = 2
    M = rng.standard_normal((n, n))
    D = np.diag(rng.uniform(0.5, 2, n)) + 0.1 * (M @ M.T)
    Kp = 100 * (np.eye(n) + 0.3 * rng.standard_normal((n, n)))
    Kd = 2 * np.eye(n) + 0.5 * rng.standard_normal((n, n))
    sigma_true = -max_real_eig(D, Kp, Kd)
    assert sigma_true > 0
    omega0 = float(np.sqrt(np.max(np.abs(np.linalg.eigvals(np.linalg.solve(D, Kp))))))
    block = lyapunov_constraints(D, Kp, Kd, omega0, sigma_min=0.0, initial=(D, Kp, Kd))
    x, stats = _solve(
        block.x,
        -block.sigma_hat,
        block.g,
        block.x0,
        block.lbx,
        block.ubx,
        block.lbg,
        block.ubg,
        **{"ipopt.tol": 1e-9, "ipopt.mu_strategy": "adaptive"},
    )
    assert stats["success"], stats["return_status"]
    sigma = omega0 * block.value(x, "lyapunov.sigma_hat")
    assert sigma <= sigma_true * (1 + 1e-9)
    assert sigma == pytest.approx(sigma_true, rel=1e-3)
    # the certificate is a genuine one: P ⪰ I and the numeric Lyapunov check agrees
    P = np.array(ca.Function("P", [block.x], [block.P], ["x"], ["P"])(x))
    assert np.linalg.eigvalsh(P)[0] > 1 - 1e-6
    assert lyapunov_certificate(D, Kp, Kd, sigma=0.99 * sigma).certified


@pytest.mark.slow
def test_lyapunov_nlp_refuses_a_decay_rate_above_the_exact_one():
    D, Kp, Kd = _stable_system(seed=21, n=2)
    sigma_true = -max_real_eig(D, Kp, Kd)
    block = lyapunov_constraints(D, Kp, Kd, 10.0, sigma_min=1.05 * sigma_true, initial=(D, Kp, Kd))
    _, stats = _solve(block.x, 0, block.g, block.x0, block.lbx, block.ubx, block.lbg, block.ubg)
    assert not stats["success"]
    assert stats["return_status"] == "Infeasible_Problem_Detected"


def test_psd_cholesky_of_a_constant_indefinite_matrix_is_infeasible():
    for X, feasible in ((np.diag([1.0, -1.0]), False), (np.array([[2.0, 1.0], [1.0, 2.0]]), True)):
        block = psd_cholesky(X, "X")
        assert block.names == ("X.L[0,0]", "X.L[1,0]", "X.L[1,1]")
        x, stats = _solve(block.x, 0, block.g, block.x0, block.lbx, block.ubx, block.lbg, block.ubg)
        if feasible:
            assert stats["success"]
            L = np.array([[x[0], 0.0], [x[1], x[2]]])
            np.testing.assert_allclose(L @ L.T, X, atol=1e-8)
        else:
            assert stats["return_status"] == "Infeasible_Problem_Detected"


def test_constraint_blocks_concatenate_with_names_and_reject_mixed_or_repeated_ones():
    a = psd_cholesky(ca.SX.sym("X", 2, 2), "A")
    b = psd_cholesky(np.eye(3), "B", X0=np.diag([4.0, 1.0, 9.0]))
    both = ConstraintBlock.concat(a, b)
    assert (both.n_x, both.n_g) == (3 + 6, 3 + 6)
    assert both.index("B.L[2,2]") == 8
    assert both.value(np.r_[np.zeros(3), b.x0], "B.L[2,2]") == pytest.approx(3.0)
    with pytest.raises(ValueError, match="unique"):
        ConstraintBlock.concat(a, a)
    with pytest.raises(ValueError, match="mix SX and MX"):
        ConstraintBlock.concat(a, psd_cholesky(ca.MX.sym("Y", 2, 2), "C"))
    with pytest.raises(ValueError, match="no variable named"):
        both.index("nope")
    with pytest.raises(ValueError, match="margin_min"):
        criterion_constraints(np.eye(2), np.eye(2), np.eye(2), 1.0, margin_min=1.5)
    with pytest.raises(ValueError, match="omega0"):
        criterion_constraints(np.eye(2), np.eye(2), np.eye(2), 0.0)


@pytest.mark.parametrize(("n", "gammas"), [(3, (30.0,)), (4, (30.0, 20.0))])
def test_skew_bound_row_is_exact_for_n3_and_conservative_for_n4(n: int, gammas: tuple):
    """‖S‖₂ ≤ ‖S‖_F/√2: equality with one skew pair (n ≤ 3), strict with two (n = 4)."""
    rng = np.random.default_rng(17)
    alpha, beta, omega0 = 900.0, 2.0, 30.0
    blocks = [alpha * np.eye(2) + g * J for g in gammas] + [alpha * np.eye(n - 2 * len(gammas))]
    L = np.linalg.cholesky(random_spd(rng, n, scales=10.0 ** rng.uniform(-1, 0, n)))
    D, Kp, Kd = L @ L.T, L @ scipy.linalg.block_diag(*blocks) @ L.T, beta * L @ L.T
    block = criterion_constraints(D, Kp, Kd, omega0)
    g = ca.Function("g", [block.x], [block.g], ["x"], ["g"])
    row = block.g_names.index("criterion.gamma_bound")
    beta_hat = beta / omega0

    def bound_row(gamma: float) -> float:  # the row at ĝ = γ/(ω0² β̂)
        x = np.zeros(block.n_x)
        x[block.index("criterion.beta_hat")] = beta_hat
        x[block.index("criterion.g_hat")] = gamma / omega0**2 / beta_hat
        return float(np.array(g(x)).ravel()[row])

    frobenius = float(np.sqrt(np.sum(np.square(gammas))))
    assert bound_row(frobenius) == pytest.approx(0.0, abs=1e-9)
    spectral = max(gammas)
    assert criterion(D, Kp, Kd).gamma == pytest.approx(spectral, rel=1e-10)
    if len(gammas) == 1:
        assert bound_row(spectral) == pytest.approx(0.0, abs=1e-9)
    else:  # the true γ violates the row: the encoding is conservative above n = 3
        assert bound_row(spectral) == pytest.approx(
            (frobenius**2 - spectral**2) / (omega0**2 * beta_hat) ** 2, rel=1e-9
        )


def _lyapunov_equation_nlp(D, Kp, Kd, sigma, omega0):
    from codesign.stability import lyapunov_equation_constraints

    n = D.shape[0]
    block = lyapunov_equation_constraints(ca.DM(D), ca.DM(Kp), ca.DM(Kd), omega0, sigma)
    # the matrices are constants here: the block is a pure feasibility problem in L
    solver = ca.nlpsol("lyapeq", "ipopt", {"x": block.x, "f": ca.sumsqr(block.x) * 0, "g": block.g},
                       {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                        "error_on_fail": False})  # fmt: skip
    x0 = block.initial_guess(D, Kp, Kd)
    solver(x0=x0, lbx=block.lbx, ubx=block.ubx, lbg=block.lbg, ubg=block.ubg)
    return solver.stats()["success"], block, x0, n


def test_lyapunov_equation_block_certifies_rates_below_the_true_decay_rate_only():
    """The joint exact-mode block is feasible iff σ_min < −max Re λ(A) (eigenvalues)."""
    rng = np.random.default_rng(3)
    n = 4
    M = rng.standard_normal((n, n))
    D = M @ M.T + n * np.eye(n)
    K = rng.standard_normal((n, n))
    Kp = 50 * (K @ K.T + np.eye(n)) + 5 * (K - K.T)
    Kd = 2 * np.eye(n) + 0.5 * (K - K.T)
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(D, Kp), -np.linalg.solve(D, Kd)]])  # fmt: skip
    sigma = -np.max(np.linalg.eigvals(A).real)
    assert sigma > 0
    ok, block, x0, _ = _lyapunov_equation_nlp(D, Kp, Kd, 0.9 * sigma, omega0=5.0)
    assert ok
    # the numeric initial guess already solves the equation (scipy's Lyapunov solver)
    residual = ca.Function("r", [block.x], [block.g])(x0)
    assert np.max(np.abs(np.asarray(residual))) < 1e-8
    ok_above, *_ = _lyapunov_equation_nlp(D, Kp, Kd, 1.1 * sigma, omega0=5.0)
    assert not ok_above
