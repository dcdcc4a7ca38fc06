"""The adaptation PI law of eq. 42 in Remark 3's algebraic-loop-free form.

Eq. 42 defines θ_i implicitly: θ_i = ∫₀ᵗ [-σ_i γ0i |S_i| θ_i + γ0i S_i ψ_i] dτ - γ1i δ_i with
δ_i = σ_i |S_i| θ_i - S_i ψ_i. Solving for θ_i (Remark 3) gives

    θ_i = (I_i + γ1i S_i ψ_i) / (1 + γ1i σ_i |S_i|),   İ_i = -σ_i γ0i |S_i| θ_i + γ0i S_i ψ_i,

so the adaptive state is the integral I_i alone. θ_i is an output of (I_i, S_i, ψ_i) at the
start of a step; I_i is advanced once per physics step by explicit Euler with the step's dt.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PIGains:
    """Design constants of eq. 42 for one fuzzy system: γ0i, γ1i, σ_i > 0 (σ_i ≥ 0 allowed)."""

    gamma0: float
    gamma1: float
    sigma: float


def pi_theta(integral: np.ndarray, S: float, psi: np.ndarray, g: PIGains) -> np.ndarray:
    """θ_i of Remark 3: (I_i + γ1i S_i ψ_i) / (1 + γ1i σ_i |S_i|)."""
    return (integral + g.gamma1 * S * psi) / (1.0 + g.gamma1 * g.sigma * abs(S))


def pi_integrand(theta: np.ndarray, S: float, psi: np.ndarray, g: PIGains) -> np.ndarray:
    """İ_i of eq. 42: -σ_i γ0i |S_i| θ_i (e-modification) + γ0i S_i ψ_i."""
    return g.gamma0 * (S * psi - g.sigma * abs(S) * theta)


def pi_delta(theta: np.ndarray, S: float, psi: np.ndarray, g: PIGains) -> np.ndarray:
    """δ_i of eq. 42, the proportional term: σ_i |S_i| θ_i - S_i ψ_i."""
    return g.sigma * abs(S) * theta - S * psi
