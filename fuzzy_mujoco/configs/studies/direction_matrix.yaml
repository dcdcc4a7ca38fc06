# The unknown-direction matrix (replaces the loop of scripts/direction_matrix.py): controller 3 with
# every Nussbaum function (N1-N4 and their s-variants) and every Table 1 choice, on both plants, for both signs of G.
# "converged" = completed with every tail RMS error < 0.05 rad (scripts/study_tables.py).
#   fuzzy-mujoco sweep fuzzy_mujoco/configs/studies/direction_matrix.yaml --out sweeps/direction_matrix
#   python scripts/study_tables.py direction sweeps/direction_matrix > docs/studies/direction_matrix.md
description: controller 3, N1-N4s x Table 1 choices x both plants x both signs of G
grid:
  base: [paper/ex1_controller3, paper/ex2_controller3]
  plant.control_direction: [1, -1]
  controller.nussbaum.function: [N1, N2, N3, N4, N1s, N2s, N3s, N4s]
  controller.nussbaum.choice: [1, 2, 3, 4]
rank_by: rms_error_tail.1
