# Example 2 (Section 5.2(a), Fig. 5): the academic MIMO plant of eq. 78 with controller 1 (eq. 39).
# Only γ0 and γ1 survive in the printed parameter list; the others are chosen and marked.
plant:
  type: academic                # eq. 78-79, non-symmetric G(x), true D = I
  control_direction: 1
  x0: [0.5, 0.0, 0.5, 0.0]      # printed: x(0) = [0.5 0 0.5 0]
sim:
  # chosen: 20 s; the paper's text prints no horizon; effect: see docs/reproduction.md
  duration: 20.0
  timestep: 0.001               # chosen: converges up to 0.01 s (README "Timesteps")
  integrator: Euler             # chosen
reference:                      # printed: y_d1 = y_d2 = sin t
  type: sinusoid
  amplitude: 1.0
  frequency: 1.0
  phase: 0.0
  offset: 0.0
disturbance:                    # printed: d1, d2 square waves, amplitude ±1, period 2π s, added to ÿ (eq. 79)
  # chosen: +1 over the first half period (phase: 0.5 starts with -1); effect: see docs/reproduction.md
  type: square
  amplitude: 1.0
  period: 6.283185307179586
controller:
  type: direct
  # chosen: λ, k1, k0 as Example 1, controller 1; the paper prints them garbled (docs/paper_choices.md)
  lambda: 2.0
  k1: 0.2
  k0: 0.2
  # printed: K0 Sign(S); Remark 9(a)'s arctan option is scaled by 2/π (docs/paper_choices.md)
  robust: {type: sign}
  adaptation:
    gamma0: 200.0               # printed: γ01 = γ02 = 200
    gamma1: 200.0               # printed: γ11 = γ12 = 200
    # chosen: as Example 1, controller 1; printed garbled, "σ1 = σ2 = 0, ..." (0 read literally);
    # effect: see docs/reproduction.md
    sigma: 0.005
    theta0: 0.0                 # printed: θ1(0) = θ2(0) = 0 (exact here: S(0) = 0, see docs/reproduction.md)
  fuzzy:
    inputs: [[x11, x12, x21, x22], [x11, x12, x21, x22]]   # printed: x11, x12, x21, x22
    # printed: 3 triangular sets on [-2, 2]; chosen: the edge sets are flat shoulders outside it;
    # effect: see docs/reproduction.md
    universe: {lo: -2.0, hi: 2.0, n_sets: 3, kind: triangular}
