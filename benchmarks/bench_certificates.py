"""Benchmark of the rounding-sound certificates of codesign.stability, against mpmath.

Run with ``python -m benchmarks certificates`` (from the repository root). It
draws 10⁶ adversarial systems in five families (200 000 each, in batches of
20 000, the order n cycling through 2…5):

- ``magnitudes``: normalised stiffness and damping anywhere in 1e-8…1e8, ``D``
  anywhere in 1e-8…1e8, the skew part of Kp steered to a margin ±1e-14…1;
- ``tiny_alpha``: ``α`` at ±1e-18…1e-6 of ``‖K̂p‖`` (the issue's example is one),
  a tiny or zero skew part of Kp;
- ``tiny_beta``: ``β`` at ±1e-18…1e-6 of ``‖K̂d‖``, a tiny or zero skew part of Kp;
- ``boundary``: the family on which the criterion is exact, margins
  ±1e-16…1e-1, hidden by a congruence with ``κ(D)`` up to 1e4 and stiffer modes;
- ``ill_conditioned_D``: ``κ(D)`` in 1e4…1e12, margins steered to ±1e-12…1, half
  of them with a tiny ``α``.

Every system that :func:`criterion` certifies is re-checked in 50-digit
arithmetic (mpmath): its claimed enclosure ``α > α − e_α`` etc. is checked by
Cholesky factorisations of ``Kp_s − (α − e_α) D``, ``Kd_s − (β − e_β) D``,
``[[(γ + e_γ) D, Kp_as], [Kp_asᵀ, (γ + e_γ) D]]`` and the same for ``δ``, then the
criterion at that corner; a system failing that gets the full 50-digit ``α, β,
γ, δ`` (eigenvalues), and it is a *false certificate* if the exact criterion
fails. The float64 criterion of the previous release (``α̂ > 0``, ``β̂ > 0``,
``α̂β̂² − β̂γ̂δ̂ − γ̂² > 0`` on the same point values) is re-checked the same way,
for the "before" column. :func:`stability_verdict` runs on all systems; its
hardest "stable" and "unstable" claims (largest error radius against the decay
rate, 100 per family and sign, plus 100 random "stable" ones) and the systems
the old criterion falsely certified are re-checked with 50-digit eigenvalues.

Prints counts per family, the times, and the cost of :func:`criterion` on 10⁴
systems of order 5; returns 1 (non-zero exit) on any false certificate or false
verdict of the current code. The whole run takes about 50 minutes on two
(shared) cores, nearly all of it in mpmath; the float64 part is about 100 s.

Import convention::

    import codesign as cds
"""

from __future__ import annotations

import concurrent.futures
import math
import os
import time
from collections import Counter
from collections.abc import Callable, Iterable

import mpmath
import numpy as np

from codesign.stability import criterion, decay_rate, stability_verdict

__all__ = ["FAMILIES", "main", "mp_criterion", "mp_max_real_eigenvalue"]

N_PER_FAMILY = 200_000
BATCH = 20_000
ORDERS = (2, 3, 4, 5)
DIGITS = 50
EIG_CHECKS = 100  # hardest verdicts re-checked by mpmath eigenvalues, per family and kind
TIMING_SYSTEMS = 10_000

J = np.array([[0.0, -1.0], [1.0, 0.0]])


# ---------------------------------------------------------------------------
# the families
# ---------------------------------------------------------------------------


def _swap(X: np.ndarray) -> np.ndarray:
    return np.swapaxes(X, -1, -2)


def _orthogonal(rng: np.random.Generator, count: int, n: int) -> np.ndarray:
    Q, R = np.linalg.qr(rng.standard_normal((count, n, n)))
    return Q * np.sign(np.diagonal(R, axis1=-2, axis2=-1))[..., None, :]


def _with_spectrum(Q: np.ndarray, eigenvalues: np.ndarray) -> np.ndarray:
    S = (Q * eigenvalues[..., None, :]) @ _swap(Q)
    return 0.5 * (S + _swap(S))


def _spd(rng: np.random.Generator, count: int, n: int, log_cond: np.ndarray) -> np.ndarray:
    """Random SPD matrices of unit norm with condition number ``10**log_cond``."""
    e = 10.0 ** (-log_cond[:, None] * rng.uniform(0.0, 1.0, (count, n)))
    e[:, 0] = 1.0
    if n > 1:
        e[np.arange(count), rng.integers(1, n, count)] = 10.0**-log_cond
    return _with_spectrum(_orthogonal(rng, count, n), e)


def _skew(rng: np.random.Generator, count: int, n: int) -> np.ndarray:
    A = rng.standard_normal((count, n, n))
    S = 0.5 * (A - _swap(A))
    return S / np.linalg.norm(S, axis=(-2, -1), keepdims=True)


def _inertia(rng: np.random.Generator, count: int, n: int, lo: float, hi: float):
    """``D = L Lᵀ`` with ``log10 κ(D)`` in ``[lo, hi]`` and scale 1e-8…1e8; ``(D, L)``."""
    D = _spd(rng, count, n, rng.uniform(lo, hi, count))
    D = D * 10.0 ** rng.uniform(-8.0, 8.0, (count, 1, 1))
    D = 0.5 * (D + _swap(D))
    return D, np.linalg.cholesky(D)


def _congruent(L: np.ndarray, X: np.ndarray) -> np.ndarray:
    return L @ X @ _swap(L)


def _scale(rng: np.random.Generator, count: int, lo: float = -8.0, hi: float = 8.0):
    return 10.0 ** rng.uniform(lo, hi, (count, 1, 1))


def _skew_factor(alpha, beta, gamma, delta, m):
    """Factor t on Kp's skew part giving margin m: t²γ² + tβγδ − (1 − m)αβ² = 0."""
    b, c = beta * gamma * delta, (1.0 - m) * alpha * beta**2
    with np.errstate(all="ignore"):
        t = 2.0 * c / (b + np.sqrt(b * b + 4.0 * gamma**2 * c))
    return np.where(np.isfinite(t) & (t > 0), t, 1.0)


def _signed_small(rng: np.random.Generator, count: int, lo: float, hi: float) -> np.ndarray:
    return rng.choice([-1.0, 1.0], count) * 10.0 ** rng.uniform(lo, hi, count)


def _steered(rng, D, L, P, S, Kd, lo: float, hi: float) -> np.ndarray:
    """``Kp = L(P + tS)Lᵀ`` with t giving a float margin ±10^U(lo, hi)."""
    count = P.shape[0]
    c = criterion(D, _congruent(L, P + S), Kd)
    m = _signed_small(rng, count, lo, hi)
    t = _skew_factor(c.alpha, c.beta, c.gamma, c.delta, m)[:, None, None]
    return _congruent(L, P + t * S)


def _damping(rng: np.random.Generator, count: int, n: int, skew: float) -> np.ndarray:
    """Unit-size damping: SPD with κ up to 1e2 plus a skew part of up to ``skew``."""
    sym = _spd(rng, count, n, rng.uniform(0.0, 2.0, count))
    return sym + rng.uniform(0.0, skew, (count, 1, 1)) * _skew(rng, count, n)


def family_magnitudes(rng: np.random.Generator, count: int, n: int):
    D, L = _inertia(rng, count, n, 0.0, 3.0)
    k, c = _scale(rng, count), _scale(rng, count)
    P = k * _spd(rng, count, n, rng.uniform(0.0, 3.0, count))
    S = k * _skew(rng, count, n)
    Kd = _congruent(L, c * _damping(rng, count, n, 2.0))
    return D, _steered(rng, D, L, P, S, Kd, -14.0, 0.0), Kd


def _tiny_eigenvalue(rng: np.random.Generator, count: int, n: int, lo: float, hi: float):
    """Unit-norm symmetric matrices with one eigenvalue ±10^U(lo, hi), the others 0.1…1."""
    e = rng.uniform(0.1, 1.0, (count, n))
    e[:, 0] = 1.0
    e[:, -1] = _signed_small(rng, count, lo, hi)
    return _with_spectrum(_orthogonal(rng, count, n), e)


def _tiny_or_zero(rng: np.random.Generator, count: int, lo: float, hi: float) -> np.ndarray:
    size = 10.0 ** rng.uniform(lo, hi, (count, 1, 1))
    return np.where(rng.uniform(size=(count, 1, 1)) < 0.25, 0.0, size)


def family_tiny_alpha(rng: np.random.Generator, count: int, n: int):
    D, L = _inertia(rng, count, n, 0.0, 4.0)
    k, c = _scale(rng, count), _scale(rng, count)
    Kp_hat = k * (_tiny_eigenvalue(rng, count, n, -18.0, -6.0)
                  + _tiny_or_zero(rng, count, -20.0, -6.0) * _skew(rng, count, n))  # fmt: skip
    Kd_hat = c * _damping(rng, count, n, 1.0)
    return D, _congruent(L, Kp_hat), _congruent(L, Kd_hat)


def family_tiny_beta(rng: np.random.Generator, count: int, n: int):
    D, L = _inertia(rng, count, n, 0.0, 4.0)
    k, c = _scale(rng, count), _scale(rng, count)
    Kp_hat = k * (_spd(rng, count, n, rng.uniform(0.0, 2.0, count))
                  + _tiny_or_zero(rng, count, -24.0, -8.0) * _skew(rng, count, n))  # fmt: skip
    Kd_hat = c * (_tiny_eigenvalue(rng, count, n, -18.0, -6.0)
                  + _tiny_or_zero(rng, count, -3.0, 0.0) * _skew(rng, count, n))  # fmt: skip
    return D, _congruent(L, Kp_hat), _congruent(L, Kd_hat)


def family_boundary(rng: np.random.Generator, count: int, n: int):
    D, L = _inertia(rng, count, n, 0.0, 4.0)
    alpha, beta = 10.0 ** rng.uniform(-8.0, 8.0, count), 10.0 ** rng.uniform(-8.0, 8.0, count)
    delta = beta * rng.uniform(0.0, 2.0, count)
    m = _signed_small(rng, count, -16.0, -1.0)
    gamma = _skew_factor(alpha, beta, 1.0, delta, m)
    Kp_hat = np.zeros((count, n, n))
    Kd_hat = np.zeros((count, n, n))
    Kp_hat[:, :2, :2] = alpha[:, None, None] * np.eye(2) + gamma[:, None, None] * J
    Kd_hat[:, :2, :2] = beta[:, None, None] * np.eye(2) - delta[:, None, None] * J
    if n > 2:  # stiffer, better damped modes that do not bind
        extra = _spd(rng, count, n - 2, rng.uniform(0.0, 1.0, count)) + 1.5 * np.eye(n - 2)
        Kp_hat[:, 2:, 2:] = alpha[:, None, None] * extra
        Kd_hat[:, 2:, 2:] = beta[:, None, None] * extra
    return D, _congruent(L, Kp_hat), _congruent(L, Kd_hat)


def family_ill_conditioned_d(rng: np.random.Generator, count: int, n: int):
    D, L = _inertia(rng, count, n, 4.0, 12.0)
    k, c = _scale(rng, count), _scale(rng, count)
    tiny = rng.uniform(size=(count, 1, 1)) < 0.5
    P = k * np.where(tiny, _tiny_eigenvalue(rng, count, n, -14.0, -4.0),
                     _spd(rng, count, n, rng.uniform(0.0, 2.0, count)))  # fmt: skip
    S = k * _skew(rng, count, n)
    Kd = _congruent(L, c * _damping(rng, count, n, 1.0))
    Kp_steered = _steered(rng, D, L, P, S, Kd, -12.0, 0.0)
    Kp = np.where(tiny, _congruent(L, P + 1e-12 * S * rng.uniform(size=(count, 1, 1))), Kp_steered)
    return D, Kp, Kd


FAMILIES: dict[str, Callable] = {
    "magnitudes": family_magnitudes,
    "tiny_alpha": family_tiny_alpha,
    "tiny_beta": family_tiny_beta,
    "boundary": family_boundary,
    "ill_conditioned_D": family_ill_conditioned_d,
}
"""Generators ``(rng, count, n) -> (D, Kp, Kd)`` of the adversarial families."""


# ---------------------------------------------------------------------------
# 50-digit references (mpmath; run in worker processes)
# ---------------------------------------------------------------------------


def _mp(X: np.ndarray) -> list[list]:
    """Exact mpf copy of a float matrix (every float is a dyadic rational)."""
    return [[mpmath.mpf(float(x)) for x in row] for row in X]


def _positive_definite(M: list[list]) -> bool:
    """Cholesky in working precision: all pivots positive ⇔ ``M ≻ 0`` (to 1e-50)."""
    n = len(M)
    L = [[mpmath.mpf(0)] * n for _ in range(n)]
    for j in range(n):
        s = M[j][j] - mpmath.fsum(L[j][k] ** 2 for k in range(j))
        if s <= 0:
            return False
        d = mpmath.sqrt(s)
        L[j][j] = d
        for i in range(j + 1, n):
            L[i][j] = (M[i][j] - mpmath.fsum(L[i][k] * L[j][k] for k in range(j))) / d
    return True


def _parts(X: list[list]) -> tuple[list[list], list[list]]:
    n = len(X)
    sym = [[(X[i][j] + X[j][i]) / 2 for j in range(n)] for i in range(n)]
    skew = [[(X[i][j] - X[j][i]) / 2 for j in range(n)] for i in range(n)]
    return sym, skew


def _shifted(S: list[list], a, D: list[list]) -> list[list]:
    n = len(S)
    return [[S[i][j] - a * D[i][j] for j in range(n)] for i in range(n)]


def _skew_below(S: list[list], g, D: list[list]) -> bool:
    """``‖D^-1/2 S D^-1/2‖₂ < g`` ⇔ ``[[gD, S], [Sᵀ, gD]] ≻ 0`` (``g = 0``: ``S = 0``)."""
    n = len(S)
    if g == 0:
        return all(S[i][j] == 0 for i in range(n) for j in range(n))
    M = [[mpmath.mpf(0)] * (2 * n) for _ in range(2 * n)]
    for i in range(n):
        for j in range(n):
            M[i][j] = M[n + i][n + j] = g * D[i][j]
            M[i][n + j] = S[i][j]
            M[n + j][i] = S[i][j]
    return _positive_definite(M)


def _enclosure_holds(system: tuple) -> bool:
    """The float64 claim ``α > a, β > b, γ < g, δ < d`` and the criterion at (a, b, g, d)."""
    D, Kp, Kd, corner = system
    with mpmath.workdps(DIGITS):
        Dm = _mp(D)
        (Ps, Pa), (Qs, Qa) = _parts(_mp(Kp)), _parts(_mp(Kd))
        a, b, g, d = (mpmath.mpf(float(x)) for x in corner)
        return (
            a > 0
            and b > 0
            and a * b**2 - b * g * d - g**2 > 0
            and _positive_definite(_shifted(Ps, a, Dm))
            and _positive_definite(_shifted(Qs, b, Dm))
            and _skew_below(Pa, g, Dm)
            and _skew_below(Qa, d, Dm)
        )


def mp_criterion(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray) -> tuple:
    """50-digit ``(α, β, γ, δ)`` by Cholesky, substitution and ``mpmath.eigsy``."""
    with mpmath.workdps(DIGITS):
        L = mpmath.cholesky(mpmath.matrix(D.tolist()))
        Li = mpmath.inverse(L)

        def normed(X):
            return Li * mpmath.matrix(X) * Li.T

        (Ps, Pa), (Qs, Qa) = _parts(_mp(Kp)), _parts(_mp(Kd))

        def least(X):
            return min(mpmath.eigsy(normed(X), eigvals_only=True))

        def norm(X):
            N = normed(X)
            return mpmath.sqrt(max(0, max(mpmath.eigsy(N.T * N, eigvals_only=True))))

        return least(Ps), least(Qs), norm(Pa), norm(Qa)


def _criterion_holds(system: tuple) -> bool:
    """The exact criterion: Kp_s, Kd_s ≻ 0 first (cheap), then the 50-digit values."""
    D, Kp, Kd = system[:3]
    with mpmath.workdps(DIGITS):
        Dm = _mp(D)
        (Ps, _), (Qs, _) = _parts(_mp(Kp)), _parts(_mp(Kd))
        zero = mpmath.mpf(0)
        if not (_positive_definite(_shifted(Ps, zero, Dm))
                and _positive_definite(_shifted(Qs, zero, Dm))):  # fmt: skip
            return False
        a, b, g, d = mp_criterion(D, Kp, Kd)
        return a > 0 and b > 0 and a * b**2 - b * g * d - g**2 > 0


def mp_max_real_eigenvalue(D: np.ndarray, Kp: np.ndarray, Kd: np.ndarray):
    """50-digit ``max Re λ`` of ``[[0, I], [−D⁻¹Kp, −D⁻¹Kd]]`` (``mpmath.eig``)."""
    n = D.shape[0]
    with mpmath.workdps(DIGITS):
        Dm = mpmath.matrix(D.tolist())
        lower = -(mpmath.inverse(Dm) * mpmath.matrix(np.hstack([Kp, Kd]).tolist()))
        A = mpmath.zeros(2 * n, 2 * n)
        for i in range(n):
            A[i, n + i] = 1
            for j in range(2 * n):
                A[n + i, j] = lower[i, j]
        return max(mpmath.re(x) for x in mpmath.eig(A, left=False, right=False))


def _max_real(system: tuple) -> float:
    return float(mp_max_real_eigenvalue(*system[:3]))


def _map(pool, fn: Callable, items: list) -> list:
    if not items:
        return []
    chunk = max(1, len(items) // (8 * (os.cpu_count() or 1)))
    return list(pool.map(fn, items, chunksize=chunk))


# ---------------------------------------------------------------------------
# the run
# ---------------------------------------------------------------------------


def _old_certified(c) -> np.ndarray:
    """The previous release's ``certified``: the formula on the float64 point values."""
    a, b, g, d = (np.asarray(x) for x in (c.alpha, c.beta, c.gamma, c.delta))
    with np.errstate(all="ignore"):
        return (a > 0) & (b > 0) & (a * b**2 - b * g * d - g**2 > 0)


def _systems(D, Kp, Kd, index: Iterable[int], corner=None) -> list[tuple]:
    out = []
    for i in index:
        extra = () if corner is None else (tuple(float(x[i]) for x in corner),)
        out.append((D[i], Kp[i], Kd[i], *extra))
    return out


def _hardest(score: np.ndarray, mask: np.ndarray, count: int) -> np.ndarray:
    index = np.flatnonzero(mask)
    return index[np.argsort(-score[index])[:count]]


def _run_family(make: Callable, pool, rng: np.random.Generator) -> Counter:
    tally: Counter = Counter()
    hard: dict[str, list] = {"stable": [], "unstable": [], "random": []}
    old_false: list[tuple] = []
    for batch in range(N_PER_FAMILY // BATCH):
        n = ORDERS[batch % len(ORDERS)]
        D, Kp, Kd = make(rng, BATCH, n)
        t0 = time.perf_counter()
        c = criterion(D, Kp, Kd)
        tally["t_criterion"] += time.perf_counter() - t0
        t0 = time.perf_counter()
        v = stability_verdict(D, Kp, Kd)
        tally["t_verdict"] += time.perf_counter() - t0
        sigma = decay_rate(D, Kp, Kd)
        verdict = np.asarray(c.verdict)
        new, old = np.asarray(c.certified), _old_certified(c)
        tally["systems"] += BATCH
        for key in ("certified", "indeterminate", "not certified"):
            tally[key] += int(np.sum(verdict == key))
        tally["old certified"] += int(old.sum())
        t0 = time.perf_counter()
        corner = (
            np.asarray(c.alpha) - np.asarray(c.alpha_error),
            np.asarray(c.beta) - np.asarray(c.beta_error),
            np.asarray(c.gamma) + np.asarray(c.gamma_error),
            np.asarray(c.delta) + np.asarray(c.delta_error),
        )
        idx_new = np.flatnonzero(new)
        held = np.array(_map(pool, _enclosure_holds, _systems(D, Kp, Kd, idx_new, corner)), bool)
        broken = idx_new[~held] if held.size else idx_new[:0]
        tally["enclosure violations"] += int(broken.size)
        idx_old_only = np.flatnonzero(old & ~new)
        todo = np.concatenate([broken, idx_old_only])
        truth = np.array(_map(pool, _criterion_holds, _systems(D, Kp, Kd, todo)), bool)
        truth_of = dict(zip(todo.tolist(), truth.tolist(), strict=True))
        false_new = [i for i in broken.tolist() if not truth_of[i]]
        false_old = [i for i in todo.tolist() if old[i] and not truth_of[i]]
        tally["false certificates"] += len(false_new)
        tally["old false certificates"] += len(false_old)
        tally["old false, margin > 0.9"] += int(np.sum(np.asarray(c.margin)[false_old] > 0.9))
        for i in false_old:  # a sample goes to the 50-digit eigenvalues below
            old_false.append((D[i], Kp[i], Kd[i], sigma[i] > 0, bool(np.asarray(v.stable)[i])))
        tally["t_mp"] += time.perf_counter() - t0
        vv = np.asarray(v.verdict)
        tally["verdict stable"] += int(np.sum(vv == "stable"))
        tally["verdict indeterminate"] += int(np.sum(vv == "indeterminate"))
        tally["verdict unstable"] += int(np.sum(vv == "unstable"))
        with np.errstate(all="ignore"):
            score = np.asarray(v.eigenvalue_error) / np.abs(np.asarray(v.decay_rate))
        score = np.where(np.isfinite(score), score, 0.0)
        bf_stable = (vv == "stable") & ~new  # stable by Bauer–Fike, not by the criterion
        for kind, mask in (("stable", bf_stable), ("unstable", vv == "unstable")):
            for i in _hardest(score, mask, EIG_CHECKS):
                hard[kind].append((score[i], D[i], Kp[i], Kd[i]))
            hard[kind] = sorted(hard[kind], key=lambda h: -h[0])[:EIG_CHECKS]
        pick = np.flatnonzero(bf_stable)
        for i in rng.choice(pick, min(pick.size, EIG_CHECKS // 10), replace=False):
            hard["random"].append((0.0, D[i], Kp[i], Kd[i]))
    t0 = time.perf_counter()
    sample = [old_false[i] for i in rng.permutation(len(old_false))[:EIG_CHECKS]]
    unstable = np.array(_map(pool, _max_real, sample)) >= 0
    tally["old false, eig checked"] = len(sample)
    tally["old false, unstable (mp eig)"] = int(unstable.sum())
    tally["old false, unstable, decay_rate > 0"] = sum(
        bool(u and h[3]) for u, h in zip(unstable, sample, strict=True)
    )
    tally["old false, unstable, verdict stable"] = sum(
        bool(u and h[4]) for u, h in zip(unstable, sample, strict=True)
    )
    for kind, items in hard.items():
        growth = _map(pool, _max_real, [h[1:] for h in items])
        tally[f"eig checks {kind}"] += len(growth)
        if kind == "unstable":
            tally["false unstable verdicts"] += int(np.sum(np.array(growth) <= 0))
        else:
            tally["false stable verdicts"] += int(np.sum(np.array(growth) >= 0))
    tally["t_mp"] += time.perf_counter() - t0
    return tally


def _timing() -> str:
    rng = np.random.default_rng(0)
    N, n = TIMING_SYSTEMS, 5
    A = rng.standard_normal((N, n, n))
    D = A @ _swap(A) / n + 0.2 * np.eye(n)
    Kp = 1e4 * (rng.standard_normal((N, n, n)) + 3 * np.eye(n))
    Kd = rng.standard_normal((N, n, n)) + 3 * np.eye(n)
    out = []
    for label, fn in (("criterion", criterion), ("decay_rate", decay_rate),
                      ("stability_verdict", stability_verdict)):  # fmt: skip
        best = math.inf
        for _ in range(5):
            t0 = time.perf_counter()
            fn(D, Kp, Kd)
            best = min(best, time.perf_counter() - t0)
        out.append(f"{label} {1e3 * best:.1f} ms")
    return f"{N} systems of order {n}, best of 5, one thread: " + ", ".join(out)


def main() -> int:
    """Run the families, print the counts and times; 1 on any false certificate or verdict."""
    workers = os.cpu_count() or 1
    print(
        f"{len(FAMILIES)} families x {N_PER_FAMILY} systems, n in {ORDERS}, batches of "
        f"{BATCH}; mpmath {DIGITS} digits in {workers} processes"
    )
    print(_timing(), flush=True)
    head = (
        f"{'family':<18} {'certified':>9} {'indeterm.':>9} {'not cert.':>9} {'false':>5} "
        f"{'old cert.':>9} {'old false':>9} {'encl.viol':>9} "
        f"{'stable':>7} {'indet.':>7} {'unstable':>8} {'false v.':>8} "
        f"{'t float':>7} {'t mp':>6}"
    )
    bad = 0
    totals: Counter = Counter()
    rows = []
    start = time.perf_counter()
    with concurrent.futures.ProcessPoolExecutor(workers) as pool:
        for k, (name, make) in enumerate(FAMILIES.items()):
            tally = _run_family(make, pool, np.random.default_rng(1000 + k))
            totals.update(tally)
            false_verdicts = tally["false stable verdicts"] + tally["false unstable verdicts"]
            bad += tally["false certificates"] + false_verdicts
            rows.append(
                f"{name:<18} {tally['certified']:9d} {tally['indeterminate']:9d} "
                f"{tally['not certified']:9d} {tally['false certificates']:5d} "
                f"{tally['old certified']:9d} {tally['old false certificates']:9d} "
                f"{tally['enclosure violations']:9d} {tally['verdict stable']:7d} "
                f"{tally['verdict indeterminate']:7d} {tally['verdict unstable']:8d} "
                f"{false_verdicts:8d} {tally['t_criterion'] + tally['t_verdict']:7.1f} "
                f"{tally['t_mp']:6.0f}"
            )
            print(f"{name}: done after {time.perf_counter() - start:.0f} s", flush=True)
            if tally["old false certificates"]:
                print(
                    f"  old false certificates: {tally['old false certificates']} "
                    f"({tally['old false, margin > 0.9']} with margin > 0.9); of "
                    f"{tally['old false, eig checked']} checked by 50-digit eigenvalues "
                    f"{tally['old false, unstable (mp eig)']} are unstable, "
                    f"{tally['old false, unstable, decay_rate > 0']} of those with "
                    f"decay_rate > 0 and {tally['old false, unstable, verdict stable']} called "
                    f"stable by stability_verdict"
                )
    print(head)
    print("\n".join(rows))
    print(
        f"mpmath re-checks: {totals['certified']} certified (enclosure), "
        f"{totals['old certified'] - totals['certified']} old-only certified (exact criterion), "
        f"{totals['eig checks stable'] + totals['eig checks random']} stable and "
        f"{totals['eig checks unstable']} unstable verdicts (eigenvalues); "
        f"total {time.perf_counter() - start:.0f} s"
    )
    print(
        f"false certificates: {totals['false certificates']} now, "
        f"{totals['old false certificates']} with the previous float64 test; "
        f"false stability verdicts: "
        f"{totals['false stable verdicts'] + totals['false unstable verdicts']}"
    )
    return 1 if bad else 0


if __name__ == "__main__":
    raise SystemExit(main())
