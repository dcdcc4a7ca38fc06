# The benchmark's condition library (issue 16): every condition written once, as physical facts
# (sensor resolution in bits, estimator cutoff in Hz, delay and periods in seconds, masses in kg) that do
# not depend on which controller runs. fuzzy_mujoco/study/conditions.py turns a fact into config keys the
# same way for every controller; `fuzzy-mujoco benchmark` and docs/benchmark.md both read this file
# (scripts/benchmark_conditions_table.py writes its table into the docs).
version: 1
task:
  duration: 20.0            # s, the paper's horizon (chosen; the paper prints none)
  tracking_tolerance: 0.05  # rad (arm): a run tracks when every output's tail RMS error is at most this
seeds:
  n: 5
  seed: 2009
  # each seed draws q1(0), q2(0) (x11, x21 on the academic plant) uniformly within ±x0_spread of the task's
  # x(0) (rates 0), the square disturbance's phase uniformly in [0, 1) of its period, and the noise stream
  x0_spread: 0.1            # rad
  pass: 4                   # a margin value holds when at least 4 of the n seeds track
estimator:
  # the velocity of every encoder condition: the exactly discretised first-order low-pass (this cutoff,
  # continuous-time) of the difference quotient of the counted angle over the controller period
  cutoff_hz: 20.0
timing:
  # physics step of every condition with a timing fact (delay, control period, lag): fine enough that a
  # delay or period is resolved to 0.2 ms; the controller keeps its own period unless the fact sets one
  fine_step: 2.0e-4         # s
tasks:
  arm:                      # Example 1 (Section 5.1): the arm of eq. 76, y_d = sin t, the paper's square d
    plant:
      type: arm
      x0: [0.25, 0.0, 0.25, 0.0]
      params: {m1: 1.0, me: 2.0, l1: 1.0, lc1: 0.5, lce: 0.6, I1: 0.12, Ie: 0.25, delta_e_deg: 30.0}
    reference: {type: sinusoid, amplitude: 1.0, frequency: 1.0, phase: 0.0, offset: 0.0}
    disturbance: {type: square, amplitude: 1.0, period: 6.283185307179586}
  academic:                 # Example 2 (Section 5.2): the academic plant of eq. 78
    plant: {type: academic, x0: [0.5, 0.0, 0.5, 0.0]}
    reference: {type: sinusoid, amplitude: 1.0, frequency: 1.0, phase: 0.0, offset: 0.0}
    disturbance: {type: square, amplitude: 1.0, period: 6.283185307179586}
  step:                     # the arm asked to hold 0.5 rad, then -0.5 rad at 10 s (smoothed steps)
    plant:
      type: arm
      x0: [0.25, 0.0, 0.25, 0.0]
      params: {m1: 1.0, me: 2.0, l1: 1.0, lc1: 0.5, lce: 0.6, I1: 0.12, Ie: 0.25, delta_e_deg: 30.0}
    reference:
      type: step
      initial: 0.25
      steps: [{t: 0.0, value: 0.5}, {t: 10.0, value: -0.5}]
      bandwidth: 10.0
    disturbance: {type: square, amplitude: 1.0, period: 6.283185307179586}
controllers:
  # an entry gives a controller section per task: `config` names a packaged config (only its `controller`
  # and `sim.timestep` are used) or `controller` is the section itself; the condition supplies the rest
  - name: direct
    label: controller 1 (direct)
    config: {arm: paper/ex1_controller1, academic: paper/ex2_controller1}
  - name: indirect
    label: controller 2 (indirect)
    config: {arm: paper/ex1_controller2, academic: paper/ex2_controller2}
  - name: nussbaum
    label: controller 3 (paper)
    config: {arm: paper/ex1_controller3, academic: paper/ex2_controller3}
  - name: nussbaum_robust
    label: controller 3 (dead zone 0.07)
    config: {arm: robust/ex1_controller3_encoder, academic: paper/ex2_controller3}
  - name: computed_torque
    label: computed torque (oracle)
    controller: {type: computed_torque, model: oracle}
  - name: computed_torque_nominal
    label: computed torque (nominal model)
    controller: {type: computed_torque, model: nominal}
  - name: smc
    label: SMC
    controller: {type: smc}
  - name: pd
    label: PD
    controller: {type: pd}
conditions:
  - {name: nominal, label: nominal, facts: {}}
  - {name: noise, label: noise 1e-3, facts: {sensor_noise: 1.0e-3}}
  - {name: encoder14, label: 14-bit encoders, facts: {encoder_bits: 14}}
  - {name: encoder14_100hz, label: "14-bit, 100 Hz estimator", facts: {encoder_bits: 14, estimator_cutoff_hz: 100.0}}
  - {name: control_1khz, label: 1 kHz control, facts: {control_period: 1.0e-3}}
  - {name: delay_2ms, label: 2 ms delay, facts: {actuator_delay: 2.0e-3}}
  - {name: lag_5ms, label: 5 ms motor lag, facts: {actuator_lag: 5.0e-3}}
  - {name: torque_limit, label: "|u| <= 20 N·m", facts: {torque_limit: 20.0}}
  - {name: friction, label: friction 0.5 N·m, facts: {joint_friction: 0.5}}
  - {name: payload, label: payload +1 kg, facts: {payload_mass: 1.0}}
  - {name: payload_at_10s, label: +1 kg at 10 s, facts: {payload_at: [10.0, 1.0]}}
  - {name: mismatch_20, label: masses +20 %, facts: {mass_mismatch: 20.0}}
  - {name: academic, label: Example 2 plant, facts: {task: academic}}
  - {name: step, label: step reference, facts: {task: step}}
axes:
  # margins: the largest value (encoder_bits: the fewest bits) at which at least `seeds.pass` of the n
  # seeds track, by bisection (geometric; integers for bits) from [lo, hi] until hi/lo <= 1.05 or the
  # values are one physics step apart; tracking is assumed to fail monotonically along an axis
  - {name: actuator_delay, label: delay, unit: s, lo: 2.0e-4, hi: 0.1}
  - {name: control_period, label: control period, unit: s, lo: 2.0e-4, hi: 0.1}
  - {name: encoder_bits, label: encoder bits, unit: bits, lo: 4, hi: 24, integer: true, fewer_is_harder: true}
  - {name: sensor_noise, label: sensor noise, unit: rad, lo: 1.0e-5, hi: 1.0}
  - {name: payload_mass, label: payload, unit: kg, lo: 0.01, hi: 50.0}
  - {name: mass_mismatch, label: masses +, unit: "%", lo: 1.0, hi: 500.0}
  - {name: mass_mismatch_minus, label: masses −, unit: "%", lo: 1.0, hi: 95.0}
