# The largest physics step at which each experiment of Section 5 converges (replaces
# scripts/timestep_study.py): every paper config at every step of the grid. The answer per
# experiment is the largest dt such that it and every smaller one converge (completed, every tail
# RMS error < 0.05 rad); scripts/study_tables.py reads it off the table.
#   fuzzy-mujoco sweep fuzzy_mujoco/configs/studies/timestep.yaml --out sweeps/timestep
#   python scripts/study_tables.py timestep sweeps/timestep > docs/studies/timestep.md
description: the six Section 5 experiments at ten physics steps
grid:
  base: [paper/ex1_controller1, paper/ex1_controller2, paper/ex1_controller3,
         paper/ex2_controller1, paper/ex2_controller2, paper/ex2_controller3]
  sim.timestep: [1.0e-4, 2.0e-4, 2.5e-4, 3.0e-4, 4.0e-4, 5.0e-4, 1.0e-3, 2.0e-3, 5.0e-3, 1.0e-2]
rank_by: rms_error_tail.1
