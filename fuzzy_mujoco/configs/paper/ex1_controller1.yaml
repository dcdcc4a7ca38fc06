# Example 1 (Section 5.1(a), Fig. 2): the horizontal two-link arm of eq. 76 with controller 1,
# the direct fuzzy adaptive controller of eq. 39 and the adaptation PI law of eq. 42.
# These are also the built-in defaults of `fuzzy-mujoco run` with no arguments.
plant:
  type: arm
  control_direction: 1          # G(x) = M(q)^-1 positive-definite (Assumption 1)
  x0: [0.25, 0.0, 0.25, 0.0]    # printed: x(0) = [0.25 0 0.25 0]
  params:                       # printed in Section 5.1
    m1: 1.0
    me: 2.0
    l1: 1.0
    lc1: 0.5
    lce: 0.6
    I1: 0.12
    Ie: 0.25
    delta_e_deg: 30.0
sim:
  # chosen: 20 s; the paper's text prints no horizon; effect: see docs/reproduction.md
  duration: 20.0
  timestep: 0.001               # chosen: converges up to 0.005 s (README "Timesteps")
  integrator: Euler             # chosen
reference:                      # printed: y_d1 = y_d2 = sin t
  type: sinusoid
  amplitude: 1.0
  frequency: 1.0
  phase: 0.0
  offset: 0.0
# printed: square waves of amplitude ±1 and period 2π s, "added to the system (76)";
# chosen: added to the joint torques (qfrc_applied), not to the accelerations; effect: see docs/reproduction.md
disturbance:
  # chosen: +1 over the first half period (phase: 0.5 starts with -1); effect: see docs/reproduction.md
  type: square
  amplitude: 1.0
  period: 6.283185307179586
controller:
  type: direct
  lambda: 2.0                   # printed: λ1 = λ2 = 2
  k1: 0.2                       # printed: k1i = 0.2
  k0: 0.2                       # printed: k0i = 0.2
  # printed: K0 Sign(S) (eq. 39); Remark 9(a)'s arctan option is scaled by 2/π (docs/paper_choices.md)
  robust: {type: sign}
  adaptation:
    gamma0: 500.0               # printed: γ01 = γ02 = 500
    gamma1: 500.0               # printed: γ11 = γ12 = 500
    sigma: 0.005                # printed: σ1 = σ2 = 0,005
    # printed: θ1(0) = θ2(0) = 0; chosen: the integral of Remark 3 starts at 0, so with S(0) = 0.5
    # θ(0) = γ1 S(0) ψ / (1 + γ1 σ |S(0)|): ‖θ(0)‖ = 86.8 and u(0) = 68.1 N·m here;
    # effect: see docs/reproduction.md
    theta0: 0.0
  fuzzy:
    inputs: [[q1, qd1, q2, qd2], [q1, qd1, q2, qd2]]   # printed: q1, q̇1, q2, q̇2
    # printed: 3 triangular sets on [-2, 2]; chosen: the edge sets are flat shoulders outside it;
    # effect: see docs/reproduction.md
    universe: {lo: -2.0, hi: 2.0, n_sets: 3, kind: triangular}
