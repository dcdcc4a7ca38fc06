# Monte-Carlo over the end-effector mass me ∈ [1, 4] kg (paper: 2 kg) and the initial joint angles
# q1(0), q2(0) ∈ [0, 0.5] rad (paper: 0.25) for the three controllers of Section 5.1 on Example 1.
# The 50 draws are the same for the three controllers (common random numbers: a difference between
# controllers is not sampling noise).
#   fuzzy-mujoco sweep fuzzy_mujoco/configs/studies/payload_montecarlo.yaml --out sweeps/payload_montecarlo
#   fuzzy-mujoco compare sweeps/payload_montecarlo --by base --out docs/studies/payload_montecarlo
description: three controllers, 50 samples of me and x(0) on Example 1
grid:
  base: [paper/ex1_controller1, paper/ex1_controller2, paper/ex1_controller3]
samples:
  n: 50
  seed: 2009
  plant.params.me: {uniform: [1.0, 4.0]}
  plant.x0[0]: {uniform: [0.0, 0.5]}
  plant.x0[2]: {uniform: [0.0, 0.5]}
rank_by: rms_error_tail.1
