<!--
  The academic MIMO plant of Boulkroune et al. (2009), Section 5.2, eq. (78)-(79):

    x11' = x12,  x12' = x21 - 0.3 sin(x11 x12) + x12^2 + (3 + cos x11) u1 + (1 + x21^2) u2 + d1(t),
    x21' = x22,  x22' = x22^2 + x11 + x12^2 - u1 + (1 + x21^2) u2 + d2(t),
    y1 = x11,    y2 = x21,

  i.e. eq. (79): y'' = F(x) + G(x) u + d(t). Eq. (78) is not a mechanism, so this model is only a
  carrier of the two double integrators y1'' and y2'': two unit-mass bodies on slide joints `y1` and
  `y2` (qpos = [x11, x21], qvel = [x12, x22]). With unit masses and nothing else acting (no gravity
  along the axes, no damping, armature, friction, limits or contacts) the joint-space inertia matrix
  is the identity and qacc = qfrc_applied exactly.

  fuzzy_mujoco.academic.AcademicPlant.apply writes, before every physics step,
      qfrc_applied = F(x) + control_direction * G(x) u + d(t)
  evaluated at the state x at the start of that step. This is a zero-order hold of the right-hand side
  of eq. (79) over one step: with the Euler integrator a step is
      qvel <- qvel + dt * (F(x) + G(x) u + d),   qpos <- qpos + dt * qvel   (semi-implicit Euler).
  With RK4 the held force is not re-evaluated at the intermediate stages (F is still held over the step).

  Actuators: none. u does not enter through MuJoCo actuators (G(x) is state dependent and not
  symmetric, which a gear cannot express), and a zero-force placeholder motor would be a trap: anything
  writing data.ctrl (a viewer slider, a runner) would add u a second time. With nu = 0 such a write
  fails loudly instead.
-->
<mujoco model="academic_mimo">
  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>

  <!--
    Gravity is zero, and both slide axes are horizontal anyway, so qfrc_bias = 0: eq. (78) has no
    gravity term. 1 ms Euler steps are this project's choice (the paper does not state a solver).
  -->
  <option timestep="0.001" integrator="Euler" gravity="0 0 0"/>

  <default>
    <default class="academic_mimo">
      <!-- Eq. (78) is a pure double integrator per output: no armature, damping, friction loss or limits. -->
      <joint type="slide" axis="1 0 0" limited="false" armature="0" damping="0" frictionloss="0"
             stiffness="0"/>
      <default class="visual">
        <!-- Geoms are for visualisation only: no contacts, and (inertiafromgeom="false") no mass. -->
        <geom type="box" size="0.05 0.05 0.05" contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="rail">
        <geom type="capsule" size="0.005" contype="0" conaffinity="0" group="2" density="0"
              rgba="0.6 0.6 0.6 0.5"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 0 3" dir="0 0 -1"/>
    <!-- Rails: the two outputs are read as positions along the world x axis, side by side. -->
    <geom name="rail_y1" class="rail" fromto="-2 0.3 0 2 0.3 0"/>
    <geom name="rail_y2" class="rail" fromto="-2 -0.3 0 2 -0.3 0"/>

    <!-- Output 1 of eq. (78): y1 = x11 = qpos[0] (m), x12 = qvel[0]. -->
    <body name="body_y1" pos="0 0.3 0" childclass="academic_mimo">
      <joint name="y1"/>
      <!--
        Unit mass, so qacc = qfrc_applied (eq. (79) is written for accelerations). The rotational
        inertia does not enter a slide joint; any valid value works.
      -->
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom name="y1_visual" class="visual" rgba="0.3 0.5 0.8 1"/>
    </body>

    <!-- Output 2 of eq. (78): y2 = x21 = qpos[1] (m), x22 = qvel[1]. -->
    <body name="body_y2" pos="0 -0.3 0" childclass="academic_mimo">
      <joint name="y2"/>
      <inertial pos="0 0 0" mass="1" diaginertia="0.01 0.01 0.01"/>
      <geom name="y2_visual" class="visual" rgba="0.8 0.5 0.3 1"/>
    </body>
  </worldbody>

  <keyframe>
    <!-- Section 5.2: x(0) = [0.5 0 0.5 0], i.e. qpos = [x11, x21] = [0.5, 0.5], qvel = [x12, x22] = 0. -->
    <key name="paper_x0" qpos="0.5 0.5" qvel="0 0"/>
  </keyframe>
</mujoco>
