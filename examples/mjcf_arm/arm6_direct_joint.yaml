# A 6-joint arm (six_joint_arm.xml, UR5-class masses, gravity on) tracking a sinusoid per joint with
# controller 1 (the direct fuzzy adaptive controller of eq. 39) in the joint (decentralised) form:
# each joint's fuzzy system reads only its own q_i and q̇_i (9 rules per joint instead of 3^12).
# All gains below are chosen for this arm (the paper has no 6-joint example); docs/mjcf.md.
plant:
  type: mjcf
  model: six_joint_arm.xml          # relative to this file's folder
  # joints: null                    # default: every hinge and slide joint (here all six)
  x0: [0, 0.25, -0.5, 0.2, 0.8, 0.3, 0, 0.4, 0, 0.4, 0, 0.5]   # x(0) on y_d(0), ẏ_d(0)
sim:
  duration: 20.0
  timestep: 0.001
  integrator: implicitfast
reference:                          # y_d,i = offset_i + amplitude_i sin(frequency_i t), frequency in rad/s
  type: sinusoid
  amplitude: [0.5, 0.4, 0.5, 0.5, 0.5, 0.5]
  frequency: [0.5, 0.5, 0.6, 0.8, 0.8, 1.0]
  phase: 0.0
  offset: [0.0, -0.5, 0.8, 0.0, 0.0, 0.0]
disturbance: {type: none}
controller:
  type: direct
  lambda: 5.0
  k1: [20.0, 60.0, 20.0, 5.0, 5.0, 1.0]     # chosen: of the order of M_ii·10/s per joint
  k0: [1.0, 2.0, 1.0, 0.2, 0.2, 0.05]
  adaptation:
    # chosen: the paper's 500 on the three big joints; the wrists (inertia ~0.05 kg·m²) chatter with
    # u peaks over 100 N·m at 500 (tail RMS e 0.04-0.05 rad), and track to 1-4e-4 rad at 50, 50, 10
    gamma0: [500.0, 500.0, 500.0, 50.0, 50.0, 10.0]
    gamma1: [500.0, 500.0, 500.0, 50.0, 50.0, 10.0]
    sigma: 0.005
  fuzzy:
    inputs: joint
    universe: {lo: -2.0, hi: 2.0, n_sets: 3, kind: triangular}
