"""The fuzzy logic system's compiled per-step core: the rules of system i active at z_i and their ψ.

The numpy API of :mod:`fuzzy_mujoco.paper.fuzzy_basis` (:class:`~fuzzy_mujoco.paper.fuzzy_basis.FuzzyBasis`)
and the controllers' torque stages run these same functions, interpreted or compiled. The algebra (rule
order, ψ = kron(μ̄_1, ..., μ̄_n), the shoulders) is in that module's docstring.
"""

from __future__ import annotations

import math

from fuzzy_mujoco.jit import helper

MEMBERSHIP_KINDS = ("triangular", "gaussian")

# Gaussian width: σ = h / (2·sqrt(2 ln 2)) makes the full width at half maximum equal to the spacing h,
# so neighbouring sets cross at membership 0.5 exactly halfway between their centres.
_FWHM_TO_SIGMA = 1.0 / (2.0 * math.sqrt(2.0 * math.log(2.0)))


# A packed rule base (what the controllers' torque stages read):
#   fz_in[j] = (source index in the signal vector, number of sets n_j, kind code)  one row per input
#   centres[j, :n_j]                                                             its set centres
#   fz_sys[i] = (first input row, number of inputs, first rule in the flat θ/I vector, number of rules)
IN_SRC, IN_NSETS, IN_KIND = range(3)
SYS_IN_OFF, SYS_N_IN, SYS_RULE_OFF, SYS_N_RULES = range(4)
KIND_TRIANGULAR, KIND_GAUSSIAN = range(2)


@helper
def triangular_pair(x, centres, j, n):
    """(k, w) of the two active triangular sets of input j (see :func:`fuzzy_mujoco.paper.fuzzy_basis.triangular_active`)."""
    x = min(max(x, centres[j, 0]), centres[j, n - 1])  # the shoulders: constant beyond the edge centres
    # k = bisect_right(centres, x) - 1 clipped to [0, n-2], i.e. #{1 <= m <= n-2: c_m <= x}
    if n <= 16:
        k = 0
        for m in range(1, n - 1):
            k += centres[j, m] <= x  # no branch: the count is data-independent work
    else:
        a, b = 0, n
        while a < b:
            mid = (a + b) // 2
            if x < centres[j, mid]:
                b = mid
            else:
                a = mid + 1
        k = min(max(a - 1, 0), n - 2)
    c0 = centres[j, k]
    c1 = centres[j, k + 1]
    # c0 <= x <= c1, so 0 <= w <= 1 exactly in IEEE arithmetic; w = 1 exactly at x == c0.
    return k, (c1 - x) / (c1 - c0)


@helper
def gaussian_weight(x, centres, j, n, a):
    """Unnormalised membership of x in gaussian set a of input j, x clipped to the universe."""
    sigma = (centres[j, 1] - centres[j, 0]) * _FWHM_TO_SIGMA
    x = min(max(x, centres[j, 0]), centres[j, n - 1])
    r = (x - centres[j, a]) / sigma
    return math.exp(-0.5 * (r * r))


@helper
def gaussian_total(x, centres, j, n):
    """Σ_a of :func:`gaussian_weight` (>= 0.5 after the clip: the normalisation of eq. 23 never is 0/0)."""
    tot = 0.0
    for a in range(n):
        tot += gaussian_weight(x, centres, j, n, a)
    return tot


@helper
def active_rules(i, sig, fz_sys, fz_in, centres, idx, val):
    """Rules of system i that can be non-zero at z_i, with their ψ (eq. 22-23); returns how many.

    ψ = kron(μ̄_1, ..., μ̄_n) (first input slowest, see the module docstring): a triangular input
    contributes its two active sets, a gaussian one all its n_j sets normalised to sum 1. Writes the
    rule indices into ``idx[i, :cnt]`` and ψ into ``val[i, :cnt]``, in increasing rule order.
    """
    in_off = fz_sys[i, SYS_IN_OFF]
    n_in = fz_sys[i, SYS_N_IN]
    cnt = 1
    idx[i, 0] = 0
    val[i, 0] = 1.0
    for jj in range(n_in):
        j = in_off + jj
        n = fz_in[j, IN_NSETS]
        x = sig[fz_in[j, IN_SRC]]
        if fz_in[j, IN_KIND] == KIND_TRIANGULAR:
            k, w = triangular_pair(x, centres, j, n)
            for q in range(cnt - 1, -1, -1):  # in place, back to front: entry q feeds 2q and 2q+1
                base = idx[i, q] * n + k
                v = val[i, q]
                idx[i, 2 * q] = base
                idx[i, 2 * q + 1] = base + 1
                val[i, 2 * q] = v * w
                val[i, 2 * q + 1] = v * (1.0 - w)
            cnt *= 2
        else:
            tot = gaussian_total(x, centres, j, n)
            for q in range(cnt - 1, -1, -1):  # entry q feeds q·n .. q·n + n - 1
                base = idx[i, q] * n
                v = val[i, q]
                for a in range(n - 1, -1, -1):
                    idx[i, q * n + a] = base + a
                    val[i, q * n + a] = v * (gaussian_weight(x, centres, j, n, a) / tot)
            cnt *= n
    return cnt
