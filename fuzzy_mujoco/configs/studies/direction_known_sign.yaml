# The second half of the direction matrix: controllers 1 and 2 (which assume the sign of G is known
# and positive) on both plants with G flipped.
#   fuzzy-mujoco sweep fuzzy_mujoco/configs/studies/direction_known_sign.yaml --out sweeps/direction_known_sign
description: controllers 1 and 2 on both plants for both signs of G
grid:
  base: [paper/ex1_controller1, paper/ex1_controller2, paper/ex2_controller1, paper/ex2_controller2]
  plant.control_direction: [1, -1]
rank_by: rms_error_tail.1
