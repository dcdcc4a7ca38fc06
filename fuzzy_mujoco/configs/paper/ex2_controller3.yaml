# Example 2 (Section 5.2(c), Fig. 7): the academic MIMO plant of eq. 78 with controller 3 (eq. 67-69).
# Only γ0 and γ1 survive in the printed parameter list; the others are chosen and marked.
plant:
  type: academic                # eq. 78-79, non-symmetric G(x), true D = I
  control_direction: 1
  x0: [0.5, 0.0, 0.5, 0.0]      # printed: x(0) = [0.5 0 0.5 0]
sim:
  duration: 20.0                # printed: the 20 s horizon of Figs. 5-7
  timestep: 0.0005              # chosen: converges up to 0.002 s (README "Timesteps")
  integrator: Euler             # chosen
reference:                      # printed: y_d1 = y_d2 = sin t
  type: sinusoid
  amplitude: 1.0
  frequency: 1.0
  phase: 0.0
  offset: 0.0
disturbance:                    # printed: d1, d2 square waves of amplitude ±1 and period 2π s, added to the accelerations
  type: square
  amplitude: 1.0
  period: 6.283185307179586
controller:
  type: nussbaum
  lambda: 2.0                   # chosen (garbled in print): as Example 1, controller 3
  k1: 0.1                       # chosen (garbled in print): as Example 1, controller 3
  k0: 0.1                       # chosen (garbled in print): as Example 1, controller 3
  robust: {type: sign}          # printed: K0 Sign(S)
  zbar: paper
  nussbaum:
    choice: 1                   # Table 1, choice 1 = eq. 67 with eq. 69
    function: N3                # printed: N(ζ) = cos(πζ/2) exp(ζ²), eq. 68
    zeta0: 0.0                  # chosen: the paper prints no ζ(0)
  adaptation:
    gamma0: 100.0               # printed: γ01 = γ02 = 100
    gamma1: 100.0               # printed: γ11 = γ12 = 100
    sigma: 0.1                  # chosen (garbled in print): as Example 1, controller 3
    theta0: 0.0                 # printed: θ1(0) = θ2(0) = 0
  fuzzy:
    inputs: [[x11, x12, x21, x22, u2], [x11, x12, x21, x22]]   # printed: z̄1 = [x11, x12, x21, x22, u2], z̄2 = [x11, x12, x21, x22]
    universe: {lo: -2.0, hi: 2.0, n_sets: 3, kind: triangular}   # printed: 3 triangular sets on [-2, 2]
    universes:
      u2: {lo: -25.0, hi: 25.0, n_sets: 3, kind: triangular}    # printed: u2 on [-25, 25]
