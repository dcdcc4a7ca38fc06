# The first robustness study (issue 11), kept as a plain sweep. The benchmark proper is now
# `fuzzy-mujoco benchmark` (issue 16; docs/benchmark.md): its conditions are physical facts from
# fuzzy_mujoco/configs/benchmark/conditions.yaml, its seeds draw x(0) and the disturbance phase, and it
# measures margins. Here the encoder cell uses the benchmark's estimator (a 20 Hz low-pass of the
# difference, defined in continuous time, so one count weighs the same at 0.2 ms and 1 ms), not the raw
# difference at each controller's own step that it used before.
# Every controller under each real-world condition, 5 seeds each.
# 7 controllers × 8 conditions × 5 seeds = 280 runs of Example 1 (the arm, 20 s, the paper's square
# disturbance and sin t references). Each controller runs at its recommended step (sim.timestep: null),
# except in the "1 kHz controller over a 0.1 ms step" condition. The seeds feed the sensor noise streams
# (sim.seed per run, from the sweep's seed and run index); conditions without noise repeat bit for bit.
#   fuzzy-mujoco sweep fuzzy_mujoco/configs/studies/robustness.yaml --out sweeps/robustness
#   python scripts/robustness_table.py sweeps/robustness --out docs/studies/robustness_sweep.md
description: robustness benchmark, 7 controllers x 8 conditions x 5 seeds on Example 1
grid:
  base:                                       # the controllers
    - {controller: {type: direct}}            # controller 1 (eq. 39), Section 5.1(a) gains
    - {controller: {type: indirect}}          # controller 2 (eq. 63), Section 5.1(b)
    - {controller: {type: nussbaum}}          # controller 3 (eq. 67-69), the paper's law
    - {controller: {type: nussbaum, nussbaum: {modification: dead_zone}}}   # controller 3, dead zone on ζ̇
    - {controller: {type: computed_torque}}   # the model-based oracle (mj_inverse on the true model)
    - {controller: {type: smc}}               # sliding mode with a boundary layer
    - {controller: {type: pd}}                # PD
  zip:                                        # the conditions, element by element:
    # nominal | noise 1e-3 | 14-bit encoders | 1 kHz over 0.1 ms | 2 ms delay | friction 0.5 N·m | +1 kg | +1 kg at 10 s
    sensor.noise.std: [0.0, 1.0e-3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]
    sensor.quantization: [null, null, 3.8349519697141e-4, null, null, null, null, null]
    sensor.velocity: [measured, measured, difference, measured, measured, measured, measured, measured]
    sensor.velocity_cutoff: [null, null, 20.0, null, null, null, null, null]
    sim.timestep: [null, null, null, 1.0e-4, null, null, null, null]
    controller.period: [null, null, null, 1.0e-3, null, null, null, null]
    actuator.delay: [0.0, 0.0, 0.0, 0.0, 2.0e-3, 0.0, 0.0, 0.0]
    plant.params.frictionloss: [0.0, 0.0, 0.0, 0.0, 0.0, 0.5, 0.0, 0.0]
    plant.payload.mass: [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    events: [[], [], [], [], [], [], [], [{t: 10.0, set: {plant.payload.mass: 1.0}}]]
samples:
  n: 5
  seed: 2009
rank_by: rms_error_tail.1
