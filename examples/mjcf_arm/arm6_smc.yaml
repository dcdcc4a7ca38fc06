# A 6-joint arm (six_joint_arm.xml, UR5-class masses, gravity on) tracking a sinusoid per joint with
# the smc baseline (its gains are the package defaults; docs/baselines.md).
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
  type: smc
