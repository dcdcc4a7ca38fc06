# How tracking with controller 1 (eqs. 39, 42) on Example 1 depends on its gains: the adaptation rate
# γ (γ0 = γ1, zipped), the σ-modification σ and the robust gain k0 (paper: γ = 500, σ = 0.005, k0 = 0.2).
#   fuzzy-mujoco sweep fuzzy_mujoco/configs/studies/gain_sensitivity.yaml --out sweeps/gain_sensitivity
#   fuzzy-mujoco compare sweeps/gain_sensitivity --out docs/studies/gain_sensitivity
description: controller 1 on Example 1, gamma x sigma x k0
base: paper/ex1_controller1
grid:
  zip:
    controller.adaptation.gamma0: [50.0, 200.0, 500.0, 1000.0, 2000.0]
    controller.adaptation.gamma1: [50.0, 200.0, 500.0, 1000.0, 2000.0]
  controller.adaptation.sigma: [0.0005, 0.005, 0.05, 0.5]
  controller.k0: [0.05, 0.2, 0.8]
rank_by: rms_error_tail.1
