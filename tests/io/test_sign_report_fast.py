"""The sign report's shortcuts give the very values of the plain computation (issue 19: the run's finish).

``minor_figures`` against ``np.sign``/``min |.|`` of ``leading_minors_batch``; ``clear_sign_pattern`` against
``sign_pattern_D``; the kept ``sample_rows`` against a fresh one; the report against the plain one."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.io import sign_report as S
from fuzzy_mujoco.paper.decomposition import MINOR_RTOL, clear_sign_pattern, sign_pattern_D, sign_pattern_of


def _plain(G):
    m = S.leading_minors_batch(G)
    return np.sign(m), float(np.min(np.abs(m)))


def _hard_stacks(rng, p):
    """Random stacks with every hard case: near-singular, exact zeros, huge, tiny, equal minima."""
    n = 400
    scale = 10.0 ** rng.uniform(-200, 200, (n, 1, 1)) if p else None
    G = rng.normal(size=(n, p, p))
    if p == 2:
        G[:40, 1] = G[:40, 0] * rng.uniform(0.5, 2, (40, 1)) + rng.normal(size=(40, 2)) * 1e-12  # det ~ 0
        G[40:60, 1] = G[40:60, 0] * 3.0  # det exactly 0 or a rounding's worth
        G[60:80, 0, 0] = 0.0
        G[80:100] = G[80]  # repeated rows: equal minima
    yield G
    yield G * scale
    yield G * 1e-160
    yield G * 1e155
    yield G[100:] * scale[100:]  # no near-singular rows
    yield np.repeat(G[120:121], 30, axis=0)


@pytest.mark.parametrize("p", [1, 2, 3])
@pytest.mark.parametrize("seed", range(4))
def test_minor_figures_are_the_plain_signs_and_least(p, seed):
    rng = np.random.default_rng(seed)
    for G in _hard_stacks(rng, p):
        signs, least = S.minor_figures(G)
        want_signs, want_least = _plain(G)
        np.testing.assert_array_equal(signs, want_signs)
        assert least == want_least


def test_minor_figures_take_the_least_from_lapack_not_the_closed_form():
    # closed form and LAPACK's det differ in the last bits here; the least must be LAPACK's
    rng = np.random.default_rng(7)
    G = rng.normal(size=(2000, 2, 2))
    m = S.leading_minors_batch(G)
    a, d = G[:, 0, 0], G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] * G[:, 1, 0]
    assert np.any(np.abs(d) != np.abs(m[:, 1])) or np.any(np.abs(a) != np.abs(m[:, 0]))
    for k in range(0, 2000, 50):
        assert S.minor_figures(G[k : k + 50])[1] == float(np.min(np.abs(m[k : k + 50])))


def test_the_least_is_lapack_s_even_where_the_closed_forms_order_the_rows_otherwise():
    # closed-form |Δ_2|: row 0 < row 1; LAPACK's: row 1 < row 0
    G = np.array(
        [
            [[9.999999999999996, -0.5915748828912162], [-0.09240806520639366, 0.690951944605641]],
            [[9.999999999999998, -0.5915748828912162], [-0.09240806520639366, 0.6909519446056409]],
        ]
    )
    closed = np.abs(G[:, 0, 0] * G[:, 1, 1] - G[:, 0, 1] * G[:, 1, 0])
    lapack = np.abs(S.leading_minors_batch(G)[:, 1])
    assert closed[0] < closed[1] and lapack[1] < lapack[0]
    assert S.minor_figures(G)[1] == lapack[1]


def test_minor_figures_check_like_leading_minors_batch():
    with pytest.raises(ValueError, match="not finite"):
        S.minor_figures(np.array([[[1.0, np.nan], [0.0, 1.0]]]))
    with pytest.raises(ValueError, match="not finite"):
        S.minor_figures(np.array([[[1.0, np.inf], [0.0, -np.inf]]]))
    with pytest.raises(ValueError, match="square"):
        S.minor_figures(np.ones((3, 2, 3)))
    # a finite G whose sum overflows is still finite
    big = np.full((1, 2, 2), 1e308)
    assert S.minor_figures(big)[0].shape == (1, 2)


def _sign_pattern_or_none(G):
    try:
        return sign_pattern_D(G)
    except ValueError:
        return None


@pytest.mark.parametrize("seed", range(3))
def test_clear_sign_pattern_is_sign_pattern_D_or_defers(seed):
    rng = np.random.default_rng(seed)
    decided = 0
    for G in _hard_stacks(rng, 2):
        for g in G:
            got = clear_sign_pattern(g)
            if got is not None:
                decided += 1
                np.testing.assert_array_equal(got, sign_pattern_D(g))
    for g in rng.normal(size=(300, 1, 1)):
        np.testing.assert_array_equal(clear_sign_pattern(g), sign_pattern_D(g))
    assert decided > 500  # it decides the ordinary cases


@pytest.mark.parametrize(
    "G",
    [
        np.zeros((2, 2)),
        np.array([[1.0, 2.0], [2.0, 4.0]]),  # Δ_2 = 0
        np.array([[1.0, 0.0], [0.0, 2 * MINOR_RTOL]]),  # Δ_2 at the tolerance
        np.array([[1.0, 0.0], [0.0, 1e-7]]),  # clear of MINOR_RTOL, not of CLEAR_RTOL
        np.array([[0.0, 1.0], [1.0, 0.0]]),  # Δ_1 = 0, Δ_2 ≠ 0
        np.array([[1e200, 0.0], [0.0, 1e200]]),
        np.array([[1e-200, 0.0], [0.0, 1e-200]]),
        np.array([[np.nan, 0.0], [0.0, 1.0]]),
        np.eye(3),
    ],
)
def test_clear_sign_pattern_defers_where_the_checks_may_decide(G):
    assert clear_sign_pattern(G) is None


def test_sign_pattern_of_is_eq57():
    s = np.array([[1.0, 1.0, -1.0], [-1.0, 1.0, -1.0], [1.0, 0.0, 1.0]])
    np.testing.assert_array_equal(sign_pattern_of(s), [[1, 1, -1], [-1, -1, -1], [1, 0, 0]])


def _plain_report(gain_matrix, xs, batch):
    G = S.gains_at(gain_matrix, xs, batch)
    m = S.leading_minors_batch(G)
    signs = np.sign(m)
    D_rows = signs * np.concatenate([np.ones((len(xs), 1)), signs[:, :-1]], axis=1)
    true_D = _sign_pattern_or_none(gain_matrix(xs[0]))
    return {
        "true_D": None if true_D is None else [float(d) for d in true_D],
        "D_constant": bool(np.all(signs != 0.0) and np.all(signs == signs[0])),
        "min_abs_leading_minor": float(np.min(np.abs(m))),
        "definite": S.definiteness(D_rows),
        "n_samples": len(xs),
    }


class _Plant:
    """G(x) = diag(x0, x1) + off-diagonal x2: every sign case by choice of x."""

    def gain_matrix(self, x):
        return np.array([[x[0], x[2]], [x[3], x[1]]])

    def gain_matrices(self, xs):
        return np.stack([self.gain_matrix(x) for x in xs])


@pytest.mark.parametrize(
    "xs",
    [
        [[1, 1, 0, 0], [2, 3, 0.1, 0.1]],  # positive
        [[-1, -1, 0, 0], [-2, -3, 0.1, 0.1]],  # negative
        [[1, -1, 0, 0], [2, -3, 0, 0]],  # constant, indefinite
        [[1, 1, 0, 0], [1, -1, 0, 0]],  # a sign change
        [[1, 1, 0, 0], [-1, -1, 0, 0]],  # D = I, then D = -I
        [[0, 1, 1, 1], [1, 1, 0, 0]],  # a zero minor at the first row
        [[1, 1, 1, 1], [1, 1, 0, 0]],  # Δ_2 = 0 at the first row
        [[1, 1e-7, 0, 0], [1, 1, 0, 0]],  # Δ_2 small, not zero: deferred to sign_pattern_D
        [[1, 1, 0, 0], [1, 0, 0, 0], [1, 1, 0, 0]],  # a zero minor later
    ],
)
@pytest.mark.parametrize("batched", [True, False])
def test_the_report_is_the_plain_report(xs, batched):
    plant, xs = _Plant(), np.array(xs, float)
    batch = plant.gain_matrices if batched else None
    assert S.report_from_samples(plant.gain_matrix, xs, batch) == _plain_report(plant.gain_matrix, xs, batch)


def test_the_first_row_s_D_comes_from_gain_matrix_when_the_sample_does_not_decide():
    calls = []

    def gain_matrix(x):
        calls.append(x)
        return np.array([[1.0, 0.0], [0.0, -1.0]])

    near = np.array([[1.0, 0.0], [0.0, 1e-9]])  # the sampled G(x0): not clear of zero
    assert S.first_row_D(gain_matrix, np.zeros(2), near) == [1.0, -1.0] and len(calls) == 1
    assert S.first_row_D(gain_matrix, np.zeros(2), np.eye(2)) == [1.0, 1.0] and len(calls) == 1


@pytest.mark.parametrize(
    ("n", "k"), [(1, 500), (7, 1), (10, 500), (20000, 500), (20001, 500), (20000, 499), (501, 500)]
)
def test_the_kept_sample_rows_are_fresh_ones_and_cannot_be_changed(n, k):
    want = np.unique(np.round(np.linspace(0, n - 1, min(n, k))).astype(int)) if k > 1 else np.zeros(1, int)
    got = S.sample_rows(n, k)
    np.testing.assert_array_equal(got, want)
    got[:] = -1  # the caller's copy
    np.testing.assert_array_equal(S.sample_rows(n, k), want)
    assert not S._sample_rows(n, k).flags.writeable
    sampler = S.SignSampler(n, 2, k)
    np.testing.assert_array_equal(sampler.rows, want)
    assert sampler._sorted == tuple(want.tolist())
    xs = np.arange(2.0 * n).reshape(n, 2)
    for lo in range(0, n, 999):
        sampler.update(xs[lo : lo + 999], lo)
    taken = want if want[-1] == n - 1 else np.append(want, n - 1)  # and the last row reached
    np.testing.assert_array_equal(sampler.samples(), xs[taken])


# ---- G = c·M⁻¹: the minors from M (the arm's gain_inverse) -------------------------------------------------
def _gains(c):
    def gains(M):
        G = np.linalg.inv(M)
        return c * (0.5 * (G + np.swapaxes(G, 1, 2)))

    return gains


def _spd_stack(rng, n=3000):
    """Symmetric M over many scales and correlations, some outside WELL_POSED, some singular."""
    m11 = 10.0 ** rng.uniform(-95, 95, n)
    m22 = m11 * 10.0 ** rng.uniform(-5, 5, n)
    rho = rng.uniform(-1, 1, n)
    rho[:50] = rng.choice([-1, 1], 50) * np.sqrt(0.99) * (1 + rng.normal(0, 1e-9, 50))  # at the bound
    rho[50:60] = 1.0  # singular
    k = n // 5
    rho[60 : 60 + k] = rng.choice([-1, 1], k) * rng.uniform(0.995, 1.0, k)  # ill posed
    M = np.empty((n, 2, 2))
    M[:, 0, 0], M[:, 1, 1] = m11, m22
    M[:, 0, 1] = M[:, 1, 0] = rho * np.sqrt(m11 * m22)
    return M


@pytest.mark.parametrize("c", [1, -1])
def test_inverse_minors_where_ok_have_lapack_s_signs_and_are_within_1e_12(c):
    M = _spd_stack(np.random.default_rng(11))
    est, ok = S.inverse_minors(M, c)
    assert 1500 < ok.sum() < len(M) - 500
    G = _gains(c)(M[ok])
    lapack = S.leading_minors_batch(G)
    np.testing.assert_array_equal(np.sign(est[ok]), np.sign(lapack))
    assert np.max(np.abs(est[ok] / lapack - 1.0)) < 1e-12
    assert not ok[50:60].any()


def test_inverse_minors_leave_the_ill_posed_rows_to_lapack():
    M = np.array([[[1.0, 0.0], [0.0, -1.0]], [[1.0, 0.9999], [0.9999, 1.0]], [[1.0, 0.1], [0.2, 1.0]], [[1e-120, 0], [0, 1]]])
    assert not S.inverse_minors(M, 1)[1].any()
    assert not S.inverse_minors(np.eye(2)[None], 0)[1].any()


@pytest.mark.parametrize("c", [1, -1])
@pytest.mark.parametrize("seed", range(3))
def test_the_report_by_inverse_is_the_plain_report(c, seed):
    rng = np.random.default_rng(seed)
    M = _spd_stack(rng, 400)[60:]  # not singular (inv would raise, as the plain report does)
    M[rng.integers(0, len(M), 40)] = M[7]  # equal minima
    xs = np.arange(len(M), dtype=float)[:, None]
    gains = _gains(c)

    def gain_matrix(x):
        return gains(M[int(x[0])][None])[0]

    def inverse(xs):
        return M[xs[:, 0].astype(int)], c, gains

    for rows in (slice(None), slice(0, 5), slice(100, 101), slice(3, None, 7)):
        plain = _plain_report(gain_matrix, xs[rows], lambda x: gains(M[x[:, 0].astype(int)]))
        assert S.report_from_samples(gain_matrix, xs[rows], None, inverse) == plain


def test_the_report_by_inverse_raises_like_the_plain_one():
    M = np.array([[[1.0, 0.0], [0.0, 1.0]], [[1.0, 1.0], [1.0, 1.0]]])  # the second is singular
    xs = np.arange(2.0)[:, None]
    with pytest.raises(np.linalg.LinAlgError):
        S.report_from_samples(None, xs, None, lambda x: (M, 1, _gains(1)))
    with pytest.raises(np.linalg.LinAlgError):
        S.report_from_samples(None, xs, lambda x: _gains(1)(M))
    M[1] = [[1.0, np.nan], [np.nan, 1.0]]
    for args in ((None, lambda x: (M, 1, _gains(1))), (lambda x: _gains(1)(M), None)):
        with pytest.raises(ValueError, match="not finite"):
            S.report_from_samples(None, xs, *args)


def _inverse_report(M, c=1):
    xs = np.arange(len(M), dtype=float)[:, None]
    gains = _gains(c)

    def gain_matrix(x):
        return gains(M[int(x[0])][None])[0]

    got = S.report_from_samples(gain_matrix, xs, None, lambda x: (M[x[:, 0].astype(int)], c, gains))
    assert got == _plain_report(gain_matrix, xs, lambda x: gains(M[x[:, 0].astype(int)]))
    return got


def test_the_least_by_inverse_is_lapack_s_where_the_closed_forms_order_the_rows_otherwise():
    M = np.array(
        [
            [[2.8576402639309193, 1.9324592829671297], [1.9324592829671297, 1.778318882035904]],
            [[2.857640263930919, 1.9324592829671299], [1.9324592829671299, 1.7783188820359044]],
        ]
    )
    est = np.abs(S.inverse_minors(M, 1)[0]).min(axis=1)
    lapack = np.abs(S.leading_minors_batch(_gains(1)(M))).min(axis=1)
    assert est[0] < est[1] and lapack[1] < lapack[0]
    assert _inverse_report(M)["min_abs_leading_minor"] == lapack[1]


def test_the_first_row_s_D_by_inverse_is_the_first_row_s():
    # row 0 ordinary, row 1 not positive definite (left to LAPACK), row 2 the least
    M = np.array([[[2.0, 0.1], [0.1, 1.0]], [[1.0, 2.0], [2.0, 1.0]], [[20.0, 0.1], [0.1, 30.0]]])
    rep = _inverse_report(M)
    assert rep["true_D"] == [1.0, 1.0] and rep["D_constant"] is False
    assert _inverse_report(M[[1, 0, 2]])["true_D"] == [-1.0, 1.0]
