<mujoco model="sprung_arm">
  <!-- Test model (tests/test_known_model.py): damped_arm.xml without its joint damping, the
       joint springs about springref kept (the standard law (12) has no damping term, so its
       convergence on an exact model needs a plant whose damping is zero). -->
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" integrator="RK4" density="0" viscosity="0" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <default>
    <default class="box_arm">
      <geom contype="0" conaffinity="0" fluidshape="ellipsoid"/>
      <joint type="hinge" armature="0.02"/>
      <site size="0.02"/>
      <default class="thruster">
        <general ctrlrange="-50 50" gear="0 0 1 0 0 0"/>
        <site type="cylinder" size="0.03 0.02"/>
      </default>
      <default class="joint_motor">
        <motor ctrlrange="-20 20"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="vehicle" pos="0 0 0" childclass="box_arm" gravcomp="1.05">
      <joint name="root" type="free"/>
      <inertial pos="0.02 -0.01 -0.04" mass="50" diaginertia="1.2 2.1 2.6"/>
      <geom name="hull" type="box" size="0.4 0.3 0.15"/>
      <site name="base" pos="0.1 0.05 0"/>
      <site name="thr_surge_port" class="thruster" pos="0 0.3 0.1" zaxis="1 0 0"/>
      <site name="thr_surge_stbd" class="thruster" pos="0 -0.3 -0.1" zaxis="1 0 0"/>
      <site name="thr_sway_fore" class="thruster" pos="0.4 0 0" zaxis="0 1 0"/>
      <site name="thr_sway_aft" class="thruster" pos="-0.4 0 0.1" zaxis="0 1 0"/>
      <site name="thr_heave_fore" class="thruster" pos="0.4 0.2 0" zaxis="0 0 1"/>
      <site name="thr_heave_aft" class="thruster" pos="-0.4 -0.2 0" zaxis="0 0 1"/>
      <body name="upper" pos="0.4 0 0.15" gravcomp="0.6">
        <joint name="shoulder" axis="0 0 1" range="-120 120" stiffness="6" springref="-20"/>
        <inertial pos="0.15 0.01 0" mass="3"
                  fullinertia="0.004 0.03 0.03 0.001 -0.0005 0.0008"/>
        <geom name="upper" type="capsule" size="0.04 0.15" pos="0.15 0 0" zaxis="1 0 0"/>
        <body name="fore" pos="0.3 0 0" gravcomp="0.4">
          <joint name="elbow" axis="0 1 0" range="-100 100" stiffness="4" springref="15"/>
          <inertial pos="0.12 0 -0.01" quat="0.96 0.1 0.2 0.15" mass="2"
                    diaginertia="0.002 0.012 0.011"/>
          <geom name="fore" type="cylinder" size="0.035 0.12" pos="0.12 0 0" zaxis="1 0 0"/>
          <body name="wrist" pos="0.24 0 0">
            <joint name="wrist" axis="1 0 0" range="-150 150" stiffness="2" springref="40"/>
            <inertial pos="0.05 0.005 0.01" mass="0.8" diaginertia="0.0008 0.0012 0.0011"/>
            <geom name="gripper" type="ellipsoid" size="0.06 0.04 0.03" pos="0.05 0 0"/>
            <site name="ee" pos="0.1 0.02 0.01" euler="10 -20 30"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="thr_surge_port" class="thruster" site="thr_surge_port"/>
    <general name="thr_surge_stbd" class="thruster" site="thr_surge_stbd"/>
    <general name="thr_sway_fore" class="thruster" site="thr_sway_fore"/>
    <general name="thr_sway_aft" class="thruster" site="thr_sway_aft"/>
    <general name="thr_heave_fore" class="thruster" site="thr_heave_fore"/>
    <general name="thr_heave_aft" class="thruster" site="thr_heave_aft"/>
    <motor name="shoulder" class="joint_motor" joint="shoulder"/>
    <motor name="elbow" class="joint_motor" joint="elbow"/>
    <motor name="wrist" class="joint_motor" joint="wrist"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="0 0 0 1 0 0 0 0.5 -0.6 0.3"/>
  </keyframe>
</mujoco>
