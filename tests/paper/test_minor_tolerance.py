"""Lemma 2's zero-minor rule at its edge: |Δ_k| <= MINOR_RTOL·‖G‖₂^k counts as zero, with ‖·‖₂ the
spectral norm (the largest singular value), as decomposition.py's comment and docs say.

diag(1, 1, δ) has ‖G‖₂ = 1 whatever δ <= 1, so its scaled Δ_3 is δ itself; its Frobenius norm is
√(2 + δ²), which would scale Δ_3 down by ~2.83 and refuse δ = 2·MINOR_RTOL.
"""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.paper.decomposition import MINOR_RTOL, gsdt_decomposition, sign_pattern_D


@pytest.mark.parametrize("fn", [sign_pattern_D, gsdt_decomposition])
def test_a_minor_below_the_tolerance_counts_as_zero_and_is_named(fn):
    G = np.diag([1.0, 0.5 * MINOR_RTOL])  # ‖G‖₂ = 1, so |Δ_2|/‖G‖₂² = MINOR_RTOL / 2
    with pytest.raises(ValueError, match=r"leading principal minor Δ_2 = det G\[:2, :2\] is zero"):
        fn(G)


def test_a_minor_just_above_the_tolerance_in_the_spectral_norm_is_kept():
    G = np.diag([1.0, 1.0, 2.0 * MINOR_RTOL])
    assert sign_pattern_D(G).tolist() == [1.0, 1.0, 1.0]
    Gs, D, T = gsdt_decomposition(G)
    np.testing.assert_allclose(Gs @ D @ T, G, rtol=0, atol=1e-15)
