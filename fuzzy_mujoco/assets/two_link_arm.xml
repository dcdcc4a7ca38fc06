<!--
  Horizontal two-link rigid arm of Boulkroune et al. (2009), Section 5.1, eq. (76)-(77).

  The arm moves in the horizontal x-y plane: both hinges turn about z, parallel to gravity, so gravity
  does no work and eq. (76) has no gravity term. Every physical number below is the paper's Section 5.1
  value; fuzzy_mujoco.plant.build_arm_spec overwrites masses, COM positions, inertias and the elbow
  position from an ArmParams, so these numbers are the documented defaults only.
  assets/README.md derives a1..a4 from them and explains the sign of the link-2 COM angle.

  State convention: qpos = [q1, q2] = [shoulder, elbow] (elbow angle relative to link 1), ctrl = [u1, u2].
-->
<mujoco model="two_link_arm">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <!-- Section 5.1 simulates eq. (76) directly; 1 ms Euler steps are this project's choice. -->
  <option timestep="0.001" integrator="Euler" gravity="0 0 -9.81"/>

  <default>
    <default class="two_link_arm">
      <!-- Eq. (76) is a rigid, frictionless model: no armature, damping, friction loss or limits. -->
      <joint type="hinge" axis="0 0 1" limited="false" armature="0" damping="0" frictionloss="0"/>
      <motor gear="1" ctrllimited="false"/>
      <site type="sphere" size="0.03" rgba="0.9 0.2 0.2 1" group="3"/>
      <default class="visual">
        <!-- Geoms are for visualisation only: no contacts, and (inertiafromgeom="false") no mass. -->
        <geom type="capsule" size="0.04" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 0 3" dir="0 0 -1"/>
    <body name="link1" childclass="two_link_arm">
      <joint name="shoulder"/>
      <!--
        Section 5.1: m1 = 1 kg, lc1 = 0.5 m (COM on the link axis), I1 = 0.12 kg m^2 about the COM (z).
        The x and y inertias do not enter planar motion; they are set equal to the z value, which
        satisfies the triangle inequality.
      -->
      <inertial pos="0.5 0 0" mass="1" diaginertia="0.12 0.12 0.12"/>
      <!-- Visual: from the shoulder to the elbow, l1 = 1 m (Section 5.1). -->
      <geom name="link1_visual" class="visual" fromto="0 0 0 1 0 0" rgba="0.3 0.5 0.8 1"/>
      <!-- Section 5.1: l1 = 1 m, the elbow sits at the end of link 1. -->
      <body name="link2" pos="1 0 0">
        <joint name="elbow"/>
        <!--
          Section 5.1: me = 2 kg, lce = 0.6 m, delta_e = 30 deg, Ie = 0.25 kg m^2 about the COM (z).
          The COM lies at angle -delta_e from the link axis:
            pos = (lce cos(delta_e), -lce sin(delta_e), 0) = (0.6 cos 30deg, -0.6 sin 30deg, 0)
                = (0.519615242270663, -0.3, 0),
          which gives M11 = a1 + 2 a3 cos q2 + 2 a4 sin q2 and h = a3 sin q2 - a4 cos q2 of eq. (76)
          (see assets/README.md). x and y inertias equal to z (triangle inequality holds).
        -->
        <inertial pos="0.519615242270663 -0.3 0" mass="2" diaginertia="0.25 0.25 0.25"/>
        <!-- Visual only: eq. (76) has no length l2; 1 m is chosen for the picture. -->
        <geom name="link2_visual" class="visual" fromto="0 0 0 1 0 0" rgba="0.8 0.5 0.3 1"/>
        <site name="end_point" pos="1 0 0"/>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- Eq. (76): u1, u2 are joint torques (N m) entering with unit gain. -->
    <motor name="shoulder_motor" class="two_link_arm" joint="shoulder"/>
    <motor name="elbow_motor" class="two_link_arm" joint="elbow"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0" qvel="0 0" ctrl="0 0"/>
  </keyframe>
</mujoco>
