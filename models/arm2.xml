<!-- A planar two-link direct-drive arm: two of this testbed's joints (rotor, compliant
     cruciform torque sensor, actuator with lag and delay), the elbow motor carried at the
     end of link 1. jtfsim edits this model by name (jtfsim/plant/arm.py) from the scenario's
     `arm` section; the values here are its defaults (docs/model.md §10).

     Angles: every hinge turns about -y, so a positive angle lifts the link in the x-z plane;
     the links lie along +x at zero angle. The vertical arm has gravity along -z (it acts on
     both joints); the horizontal arm has gravity along the axes (no torque on either).
     theta_i is rotor i against its stator, the sensor hinge i is link i against rotor i.

     Geometry is for looking only, as for the joint: every geom is visual-only (contype 0,
     conaffinity 0, mass 0) and every moving body has an explicit inertial. -->
<mujoco model="jtf_arm2">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.0001" integrator="implicitfast" gravity="0 0 -9.81">
    <flag contact="disable"/>
  </option>

  <visual>
    <global offwidth="1920" offheight="1088"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.25 0.25 0.25" specular="0.05 0.05 0.05"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.74 0.76 0.79" rgb2="0.68 0.70 0.73"
             width="512" height="512"/>
    <material name="grid" texture="grid" texrepeat="8 8" reflectance="0.05"/>
    <material name="stator" rgba="0.22 0.24 0.27 1"/>
    <material name="steel" rgba="0.50 0.52 0.55 1" specular="0.5" shininess="0.5"/>
    <material name="marker" rgba="1.0 0.62 0.05 1"/>
    <material name="gauge" rgba="0.80 0.55 0.20 1" specular="0.5"/>
    <material name="link" rgba="0.16 0.36 0.66 1" specular="0.3"/>
  </asset>

  <default>
    <geom contype="0" conaffinity="0" mass="0" group="1"/>
    <joint axis="0 -1 0"/>
  </default>

  <worldbody>
    <light name="key" pos="-0.9 -1.8 1.2" dir="0.45 0.8 -0.55" diffuse="0.55 0.55 0.55" castshadow="false"/>
    <light name="fill" pos="1.2 -1.2 0.3" dir="-0.7 0.7 -0.2" diffuse="0.25 0.25 0.25" castshadow="false"/>
    <camera name="front" pos="0.25 -2.3 0.0" xyaxes="1 0 0 0 0 1" fovy="40"/>
    <geom name="floor" type="plane" pos="0 0 -0.75" size="2 2 0.05" material="grid"/>
    <geom name="backdrop" type="plane" pos="0 0.5 0" zaxis="0 -1 0" size="2 1.2 0.05" material="grid"/>
    <geom name="stator_1" type="cylinder" size="0.12 0.04" pos="0 0.09 0" zaxis="0 1 0" material="stator"/>
    <geom name="pedestal" type="box" size="0.08 0.04 0.35" pos="0 0.09 -0.38" material="stator"/>

    <body name="rotor_1">
      <inertial pos="0 0 0" mass="5.0" diaginertia="0.2 0.2 0.2"/>
      <joint name="rotor_1" type="hinge" damping="0.5"/>
      <geom name="rotor_1_geom" type="cylinder" size="0.1 0.015" pos="0 0.035 0" zaxis="0 1 0" material="steel"/>
      <geom name="rotor_1_marker" type="box" size="0.025 0.004 0.012" pos="0.075 0.018 0" material="marker"/>
      <body name="link_1">
        <joint name="sensor_1" type="hinge" stiffness="2.0e5" damping="8.0"/>
        <site name="sensor_1_site" pos="0 0 0"/>
        <inertial pos="0.175 0 0" mass="2.0" diaginertia="0.0204 0.0204 0.0204"/>
        <geom name="spokes_1a" type="box" size="0.05 0.006 0.007" pos="0 -0.01 0" material="gauge"/>
        <geom name="spokes_1b" type="box" size="0.007 0.006 0.05" pos="0 -0.01 0" material="gauge"/>
        <geom name="link_1_bar" type="capsule" size="0.018" fromto="0 -0.04 0 0.35 -0.04 0" material="link"/>
        <geom name="stator_2" type="cylinder" size="0.08 0.03" pos="0.35 -0.08 0" zaxis="0 1 0" material="stator"/>
        <body name="rotor_2" pos="0.35 0 0">
          <inertial pos="0 0 0" mass="3.0" diaginertia="0.2 0.2 0.2"/>
          <joint name="rotor_2" type="hinge" damping="0.5"/>
          <geom name="rotor_2_geom" type="cylinder" size="0.07 0.012" pos="0 -0.12 0" zaxis="0 1 0" material="steel"/>
          <geom name="rotor_2_marker" type="box" size="0.02 0.004 0.01" pos="0.05 -0.134 0" material="marker"/>
          <body name="link_2">
            <joint name="sensor_2" type="hinge" stiffness="2.0e5" damping="8.0"/>
            <site name="sensor_2_site" pos="0 0 0"/>
            <inertial pos="0.15 0 0" mass="1.5" diaginertia="0.01125 0.01125 0.01125"/>
            <geom name="spokes_2a" type="box" size="0.04 0.005 0.006" pos="0 -0.15 0" material="gauge"/>
            <geom name="spokes_2b" type="box" size="0.006 0.005 0.04" pos="0 -0.15 0" material="gauge"/>
            <geom name="link_2_bar" type="capsule" size="0.015" fromto="0 -0.16 0 0.30 -0.16 0" material="link"/>
            <body name="payload" pos="0.30 0 0">
              <inertial pos="0 0 0" mass="0" diaginertia="0 0 0"/>
              <site name="tip" pos="0 -0.16 0"/>
              <geom name="payload_geom" type="sphere" size="0.03" pos="0 -0.16 0" material="steel"/>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <general name="motor_1" joint="rotor_1" dyntype="filterexact" dynprm="0.0015"
             gainprm="1" biastype="none" ctrlrange="-150 150" forcerange="-150 150"
             delay="0.0005" nsample="50"/>
    <general name="motor_2" joint="rotor_2" dyntype="filterexact" dynprm="0.0015"
             gainprm="1" biastype="none" ctrlrange="-150 150" forcerange="-150 150"
             delay="0.0005" nsample="50"/>
  </actuator>
</mujoco>
