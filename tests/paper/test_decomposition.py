"""Lemma 2, eq. 57: G = Gs·D·T with Gs SPD, D = diag(±1), T unit upper triangular."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from fuzzy_mujoco.paper.decomposition import gsdt_decomposition, leading_principal_minors, sign_pattern_D

KINDS = ("general", "symmetric", "spd", "negdef", "sym_indefinite")


def scaled_minors(G: np.ndarray) -> np.ndarray:
    return leading_principal_minors(G / np.linalg.norm(G, 2))


def draw(rng: np.random.Generator, p: int, kind: str) -> np.ndarray:
    """A random p×p matrix of the given kind whose leading minors are all well away from zero."""
    while True:
        A = rng.normal(size=(p, p)) * rng.choice([1e-3, 1.0, 1e3])
        if kind == "general":
            G = A
        elif kind == "symmetric":
            G = A + A.T
        elif kind == "spd":
            G = A @ A.T + 0.1 * np.abs(A).max() ** 2 * np.eye(p)
        elif kind == "negdef":
            G = -(A @ A.T + 0.1 * np.abs(A).max() ** 2 * np.eye(p))
        else:  # symmetric with eigenvalues of both signs
            Q, _ = np.linalg.qr(A)
            lam = rng.uniform(0.5, 2.0, size=p) * rng.choice([-1.0, 1.0], size=p)
            if p > 1:
                lam[:2] = [abs(lam[0]), -abs(lam[1])]
            G = (Q * lam) @ Q.T
        if np.all(np.abs(scaled_minors(G)) > 1e-3):
            return G


def check_decomposition(G: np.ndarray, rtol: float = 1e-10) -> None:
    Gs, D, T = gsdt_decomposition(G)
    p = G.shape[0]
    assert Gs.shape == D.shape == T.shape == (p, p)
    np.testing.assert_allclose(Gs @ D @ T, G, rtol=0, atol=rtol * np.linalg.norm(G, 2))
    np.testing.assert_array_equal(Gs, Gs.T)
    assert np.all(np.linalg.eigvalsh(Gs) > 0.0)
    np.testing.assert_array_equal(np.tril(T, -1), 0.0)
    np.testing.assert_array_equal(np.diag(T), 1.0)
    np.testing.assert_array_equal(D, np.diag(np.diag(D)))
    delta = np.concatenate([[1.0], leading_principal_minors(G)])
    expected = np.sign(delta[1:]) * np.sign(delta[:-1])
    np.testing.assert_array_equal(np.diag(D), expected)
    np.testing.assert_array_equal(sign_pattern_D(G), expected)


@pytest.mark.parametrize("kind", KINDS)
@pytest.mark.parametrize("p", range(1, 7))
def test_random_matrices_decompose(p, kind):
    rng = np.random.default_rng(1000 * p + KINDS.index(kind))
    for _ in range(40):
        check_decomposition(draw(rng, p, kind))


@pytest.mark.parametrize("p", range(1, 7))
def test_definite_matrices_give_plus_minus_identity(p):
    rng = np.random.default_rng(p)
    for _ in range(20):
        spd = draw(rng, p, "spd")
        np.testing.assert_array_equal(gsdt_decomposition(spd)[1], np.eye(p))
        np.testing.assert_array_equal(gsdt_decomposition(-spd)[1], -np.eye(p))
        # for a symmetric matrix with D = I, Gs = G and T = I: the decomposition is G itself
        Gs, _, T = gsdt_decomposition(spd)
        np.testing.assert_allclose(Gs, spd, atol=1e-12 * np.linalg.norm(spd, 2))
        np.testing.assert_allclose(T, np.eye(p), atol=1e-12)


def test_hand_computed_2x2():
    # G = [[2, 1], [4, -1]]: Δ1 = 2, Δ2 = -6, L = [[1, 0], [2, 1]], D0 = diag(2, -3), U = [[1, 0.5], [0, 1]]
    G = np.array([[2.0, 1.0], [4.0, -1.0]])
    Gs, D, T = gsdt_decomposition(G)
    np.testing.assert_allclose(leading_principal_minors(G), [2.0, -6.0])
    np.testing.assert_array_equal(D, np.diag([1.0, -1.0]))
    np.testing.assert_allclose(Gs, [[2.0, 4.0], [4.0, 11.0]])  # L |D0| Lᵀ
    # T = D L^{-T} D U = [[1, 2.5], [0, 1]]
    np.testing.assert_allclose(T, [[1.0, 2.5], [0.0, 1.0]])
    np.testing.assert_allclose(Gs @ D @ T, G)


def test_scalar_case():
    Gs, D, T = gsdt_decomposition(np.array([[-3.0]]))
    np.testing.assert_array_equal(Gs, [[3.0]])
    np.testing.assert_array_equal(D, [[-1.0]])
    np.testing.assert_array_equal(T, [[1.0]])


@pytest.mark.parametrize("G, k", [
    ([[0.0, 1.0], [1.0, 0.0]], 1),
    ([[1.0, 2.0], [2.0, 4.0]], 2),
    ([[1.0, 0.0, 0.0], [0.0, 1.0, 1.0], [0.0, 1.0, 1.0]], 3),
    ([[1.0, 1.0, 5.0], [1.0, 1.0, -2.0], [3.0, 1.0, 0.0]], 2),   # invertible, but Δ2 = 0
    ([[1e-20, 1.0], [1.0, 1.0]], 1),                              # zero relative to ‖G‖
    (np.zeros((3, 3)), 1),
])
def test_zero_leading_minor_raises(G, k):
    for f in (gsdt_decomposition, sign_pattern_D):
        with pytest.raises(ValueError, match=f"minor Δ_{k}"):
            f(np.array(G))


def test_scale_invariance_of_the_zero_test():
    G = np.array([[2.0, 1.0], [4.0, -1.0]])
    for scale in (1e-150, 1e-30, 1.0, 1e30, 1e150):
        Gs, D, T = gsdt_decomposition(scale * G)
        np.testing.assert_array_equal(D, np.diag([1.0, -1.0]))
        np.testing.assert_allclose(T, [[1.0, 2.5], [0.0, 1.0]])
        np.testing.assert_allclose(Gs @ D @ T, scale * G, rtol=1e-14)


@pytest.mark.parametrize("G", [np.zeros((2, 3)), np.zeros(3), np.zeros((0, 0)), [[1.0, np.nan], [0.0, 1.0]],
                               [[np.inf]]])
@pytest.mark.parametrize("f", [gsdt_decomposition, sign_pattern_D, leading_principal_minors])
def test_bad_shapes_and_values_raise(G, f):
    with pytest.raises(ValueError):
        f(np.array(G))


entries = st.one_of(st.floats(-10.0, 10.0), st.integers(-2, 2).map(float))


@settings(max_examples=200, deadline=None)
@given(st.integers(1, 5).flatmap(lambda p: arrays(np.float64, (p, p), elements=entries)))
@example(np.array([[6.103515625e-05, 0, 0, 1.47746416], [0, 1.0, 0, 0], [1.0, 0, 1.0, 0], [0, 0, 0, 1.0]]))
def test_property_decomposes_or_raises_value_error(G):
    try:
        Gs, D, T = gsdt_decomposition(G)
    except ValueError:
        minors = scaled_minors(G) if np.any(G) else np.zeros(1)
        assert np.min(np.abs(minors)) <= 1e-12 * 1.01
        return
    assert np.all(np.abs(scaled_minors(G)) > 1e-12 * 0.99)
    np.testing.assert_array_equal(Gs, Gs.T)
    np.testing.assert_array_equal(np.tril(T, -1), 0.0)
    np.testing.assert_array_equal(np.diag(T), 1.0)
    assert set(np.diag(D)) <= {-1.0, 1.0}
    # backward error of elimination without pivoting scales with the size of the factors
    scale = np.linalg.norm(Gs, 2) * np.linalg.norm(T, 2)
    np.testing.assert_allclose(Gs @ D @ T, G, rtol=0, atol=1e-13 * scale)
    # well-conditioned leading minors bound the multipliers (≤ ~max|G|/1e-2), so the error is ≤ 1e-8‖G‖;
    # below that the growth is only bounded by ‖Gs‖‖T‖ (above). A threshold of 1e-6 was too loose:
    # Hypothesis found G00 = 6.1e-5 with G03 = 1.48, multiplier 16384, error 2.3e-8 > 1e-8‖G‖.
    if np.min(np.abs(scaled_minors(G))) > 1e-2:
        np.testing.assert_allclose(Gs @ D @ T, G, rtol=0, atol=1e-8 * np.linalg.norm(G, 2))
        assert np.all(np.linalg.eigvalsh(Gs) > 0.0)


def test_exactly_singular_blocks_do_not_warn():
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        G = np.array([[0.0, 0.0], [2.22507386e-311, 1.0]])  # a subnormal pivot makes LAPACK divide by 0
        np.testing.assert_array_equal(leading_principal_minors(G), [0.0, 0.0])
        with pytest.raises(ValueError, match="minor Δ_1"):
            gsdt_decomposition(G)


def test_an_integer_matrix_decomposes_like_its_float_copy():
    from fuzzy_mujoco.paper.decomposition import gsdt_decomposition

    G = np.array([[2, 1], [3, -4]])  # ints: the elimination must work in floats
    for a, b in zip(gsdt_decomposition(G), gsdt_decomposition(G.astype(float))):
        np.testing.assert_array_equal(a, b)
    Gs, D, T = gsdt_decomposition(G)
    np.testing.assert_allclose(Gs @ D @ T, G, rtol=1e-14)


def test_zero_and_singular_matrices_cite_lemma_2():
    from fuzzy_mujoco.paper.decomposition import gsdt_decomposition

    for G in (np.zeros((2, 2)), np.array([[0.0, 1.0], [1.0, 0.0]])):
        with pytest.raises(ValueError, match=r"Lemma 2 \(eq\. 57\) needs every leading principal minor non-zero$"):
            gsdt_decomposition(G)


def test_decomposition_errors_name_the_function():
    from fuzzy_mujoco.paper.decomposition import gsdt_decomposition, leading_principal_minors, sign_pattern_D

    for f in (gsdt_decomposition, sign_pattern_D):
        with pytest.raises(ValueError, match=rf"^{f.__name__}: leading principal minor Δ_1 = det G\[:1, :1\] is zero"):
            f(np.array([[0.0, 1.0], [1.0, 0.0]]))
    for f in (gsdt_decomposition, sign_pattern_D, leading_principal_minors):
        with pytest.raises(ValueError, match=rf"^{f.__name__}: "):
            f(np.ones((2, 3)))
