<!--
  A 6-joint industrial arm of the UR5 class, for plant.type: mjcf (docs/mjcf.md).

  Link masses and lengths are of the order of a UR5's published ones (base-shoulder 3.7 kg, upper arm
  8.4 kg and 0.425 m, forearm 2.3 kg and 0.392 m, three wrist links of 1.2, 1.2 and 0.19 kg); the
  inertias are those of solid cylinders of the link's size. Each joint has the reflected rotor inertia
  of a geared motor (armature) and a little viscous damping, as a real arm does. Gravity is on (-z).
  The links do not collide (contype 0): the plant is the rigid chain under gravity. No actuators:
  fuzzy-mujoco adds one torque motor per chosen joint through MjSpec.
-->
<mujoco model="six_joint_arm">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>
  <option timestep="0.001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <default>
    <joint type="hinge" limited="false" damping="0.5" armature="0.2"/>
    <geom type="capsule" contype="0" conaffinity="0" density="0" rgba="0.6 0.65 0.7 1"/>
    <default class="wrist">
      <joint damping="0.1" armature="0.05"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="1 1 0.01" rgba="0.9 0.9 0.9 1"/>
    <body name="base_link" pos="0 0 0.089">
      <joint name="shoulder_pan" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="3.7" diaginertia="0.0103 0.0103 0.0067"/>
      <geom fromto="0 0 -0.089 0 0 0.05" size="0.06"/>
      <body name="upper_arm" pos="0 0.136 0">
        <joint name="shoulder_lift" axis="0 1 0"/>
        <inertial pos="0 0 0.2125" mass="8.393" diaginertia="0.1338 0.1338 0.0151"/>
        <geom fromto="0 0 0 0 0 0.425" size="0.05"/>
        <body name="forearm" pos="0 -0.12 0.425">
          <joint name="elbow" axis="0 1 0"/>
          <inertial pos="0 0 0.196" mass="2.275" diaginertia="0.0312 0.0312 0.0041"/>
          <geom fromto="0 0 0 0 0 0.392" size="0.04"/>
          <body name="wrist_1_link" pos="0 0 0.392">
            <joint name="wrist_1" axis="0 1 0" class="wrist"/>
            <inertial pos="0 0.093 0" mass="1.219" diaginertia="0.0025 0.0025 0.0022"/>
            <geom fromto="0 0 0 0 0.093 0" size="0.035"/>
            <body name="wrist_2_link" pos="0 0.093 0">
              <joint name="wrist_2" axis="0 0 1" class="wrist"/>
              <inertial pos="0 0 0.0475" mass="1.219" diaginertia="0.0025 0.0025 0.0022"/>
              <geom fromto="0 0 0 0 0 0.095" size="0.035"/>
              <body name="wrist_3_link" pos="0 0 0.095">
                <joint name="wrist_3" axis="0 1 0" class="wrist"/>
                <inertial pos="0 0.041 0" mass="0.1879" diaginertia="0.00017 0.00017 0.00013"/>
                <geom fromto="0 0 0 0 0.082 0" size="0.03" rgba="0.8 0.4 0.2 1"/>
                <site name="end_point" pos="0 0.082 0" size="0.02"/>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
