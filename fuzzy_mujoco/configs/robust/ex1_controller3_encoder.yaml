# Example 1 (arm) with controller 3 under real sensing (issue 16): 14-bit encoders (2π/2^14 rad per count),
# the velocity by the benchmark's estimator (a first-order low-pass of the difference quotient, 20 Hz
# cutoff, exactly discretised for the 0.2 ms period), and the opt-in dead zone on S in the Nussbaum update
# with δ = 0.07 rad/s, about twice the RMS noise of the sensed S on this cell (0.031 rad/s: S_sensed − S_true over
# the last 25 % of 20 s, measured by scripts/controller3_sensing.py; docs/controller3_sensing.txt).
# chosen, all three; see docs/robustness.md "Controller 3 under real sensing" for what each one does:
# without the dead zone the same sensing diverges (t = 62.3 s at the paper's x(0)); with a 50 Hz cutoff
# a dead zone of 0.02 diverges at 31.6 s and 0.05 at 113.7 s.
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
  duration: 300.0               # chosen: the issue's 300 s
  timestep: 0.0002              # chosen: converges over 20 s up to 2.5e-4 s (README "Timesteps")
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
  type: nussbaum
  lambda: 2.0                   # printed: λ1 = λ2 = 2
  k1: 0.1                       # printed: k1i = 0.1
  k0: 0.1                       # printed: k0i = 0.1
  # printed: K0 Sign(S); Remark 9(a)'s arctan option is scaled by 2/π (docs/paper_choices.md)
  robust: {type: sign}
  # unused while fuzzy.inputs is set; chosen there: Section 5.1's z̄_i, without the S that eq. 61
  # puts in z̄_i; effect: see docs/reproduction.md
  zbar: paper
  nussbaum:
    choice: 1                   # Table 1, choice 1 = eq. 67 with eq. 69
    # printed: N(ζ) = cos(πζ/2) exp(ζ²), eq. 68 (N4, unused here, is extended to ζ < 0 with ln(1+|ζ|))
    function: N3
    zeta0: 0.0                  # chosen: the paper prints no ζ(0)
    modification: dead_zone     # chosen: ζ̇ = 0 while every |S_i| <= δ (not the paper's eq. 69)
    dead_zone_width: 0.07       # chosen: δ in rad/s, about twice the RMS noise of the sensed S here (0.031)
  adaptation:
    gamma0: 200.0               # printed: γ01 = γ02 = 200
    gamma1: 200.0               # printed: γ11 = γ12 = 200
    sigma: 0.1                  # printed: σ1 = σ2 = 0.1
    # printed: θ1(0) = θ2(0) = 0; chosen: the integral of Remark 3 starts at 0, so with S(0) = 0.5
    # θ(0) = γ1 S(0) ψ / (1 + γ1 σ |S(0)|) (‖θ(0)‖ = 5.7, 7.1 here); effect: see docs/reproduction.md
    theta0: 0.0
  fuzzy:
    inputs: [[q1, qd1, q2, qd2, u2], [q1, qd1, q2, qd2]]   # printed: z̄1 = [q1, qd1, q2, qd2, u2], z̄2 = [q1, qd1, q2, qd2]
    # printed: 3 triangular sets on [-2, 2]; chosen: the edge sets are flat shoulders outside it;
    # effect: see docs/reproduction.md
    universe: {lo: -2.0, hi: 2.0, n_sets: 3, kind: triangular}
    universes:
      u2: {lo: -25.0, hi: 25.0, n_sets: 3, kind: triangular}    # printed: u2 on [-25, 25]
sensor:
  quantization: 0.0003834951969714103   # 2π / 2^14 rad per count (14-bit encoders)
  velocity: difference
  velocity_cutoff: 20.0              # Hz, the benchmark's estimator
