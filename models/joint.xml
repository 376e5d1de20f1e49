<!-- Direct-drive joint with a compliant cruciform torque sensor (Aghili, Buehler,
     Hollerbach). Rotor hinge on a horizontal axis (y); the link hangs from the
     rotor through the compliant sensor hinge; the 7.2 kg payload sits at an
     adjustable radius below the axis. jtfsim edits this model by name
     (jtfsim/plant/mjcf.py); the values here are the defaults of docs/model.md §2.

     Geometry is for looking only (docs/model.md §4): every geom is visual-only
     (contype 0, conaffinity 0, mass 0) and every moving body has an explicit
     inertial, so the geoms, the lights, the floor and the camera change nothing
     in the dynamics (tests/test_visual.py checks it bit for bit). Sizes are to
     scale: a 0.2 kg m^2 rotor disc, the sensor's four spokes between the rotor
     hub and the link flange, the link bar and a 7.2 kg steel payload. -->
<mujoco model="jtf_joint">
  <compiler angle="radian" autolimits="true"/>
  <!-- physics step: omega_max * h <= 0.25 for the default sensor stiffness -->
  <option timestep="0.0001" integrator="implicitfast" gravity="0 0 -9.81">
    <!-- nothing touches anything: without this the collision pass walks the visual geoms each step -->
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
    <!-- visual-only: no contacts, no mass (bodies carry explicit inertials) -->
    <geom contype="0" conaffinity="0" mass="0" group="1"/>
  </default>

  <worldbody>
    <light name="key" pos="-0.9 -1.8 1.2" dir="0.45 0.8 -0.55" diffuse="0.55 0.55 0.55" castshadow="false"/>
    <light name="fill" pos="1.2 -1.2 0.3" dir="-0.7 0.7 -0.2" diffuse="0.25 0.25 0.25" castshadow="false"/>
    <geom name="floor" type="plane" pos="0 0 -1.05" size="2 2 0.05" material="grid"/>
    <geom name="backdrop" type="plane" pos="0 0.5 0" zaxis="0 -1 0" size="2 1.2 0.05" material="grid"/>
    <!-- the motor's stator and its pedestal, fixed to the ground -->
    <geom name="stator" type="cylinder" size="0.25 0.05" pos="0 0.11 0" zaxis="0 1 0" material="stator"/>
    <geom name="pedestal" type="box" size="0.16 0.05 0.42" pos="0 0.11 -0.63" material="stator"/>

    <body name="rotor">
      <inertial pos="0 0 0" mass="5.0" diaginertia="0.2 0.2 0.2"/>
      <joint name="rotor" type="hinge" axis="0 1 0" damping="0.5"/>
      <!-- follows the rotor's position, keeps its world orientation: a steady front view -->
      <camera name="tracking" mode="track" pos="0 -2.4 -0.24" xyaxes="1 0 0 0 0 1" fovy="38"/>
      <geom name="rotor_geom" type="cylinder" size="0.2 0.02" pos="0 0.04 0" zaxis="0 1 0" material="steel"/>
      <!-- a marker on the rotor's face so its rotation is visible -->
      <geom name="rotor_marker" type="box" size="0.04 0.004 0.022" pos="0.15 0.016 0" material="marker"/>
      <geom name="rotor_hub" type="cylinder" size="0.045 0.02" pos="0 0 0" zaxis="0 1 0" material="steel"/>
      <body name="link">
        <!-- theta_sensor = theta_link - theta_rotor; spring-damper = the sensor's compliance -->
        <joint name="sensor" type="hinge" axis="0 1 0" stiffness="2.0e5" damping="8.0"/>
        <site name="sensor_site" pos="0 0 0"/>
        <!-- the cruciform sensor: four spokes from the rotor hub out to the link flange -->
        <geom name="spoke_px" type="box" size="0.035 0.008 0.009" pos="0.08 -0.012 0" material="gauge"/>
        <geom name="spoke_nx" type="box" size="0.035 0.008 0.009" pos="-0.08 -0.012 0" material="gauge"/>
        <geom name="spoke_pz" type="box" size="0.009 0.008 0.035" pos="0 -0.012 0.08" material="gauge"/>
        <geom name="spoke_nz" type="box" size="0.009 0.008 0.035" pos="0 -0.012 -0.08" material="gauge"/>
        <geom name="flange" type="cylinder" size="0.13 0.006" pos="0 -0.028 0" zaxis="0 1 0" rgba="0.16 0.36 0.66 0.35"/>
        <!-- from the axis to the payload; its length follows the payload radius (jtfsim/plant/mjcf.py) -->
        <geom name="link_bar" type="capsule" size="0.02" fromto="0 -0.05 0 0 -0.05 -0.3117" material="link"/>
        <body name="payload" pos="0 0 -0.3117">
          <inertial pos="0 0 0" mass="7.2" diaginertia="0.001 0.001 0.001"/>
          <!-- 7.2 kg of steel is a sphere of 0.061 m radius -->
          <geom name="payload_geom" type="sphere" size="0.061" pos="0 -0.05 0" material="steel"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <!-- "the real hardware": H(s) = exp(-sT) / (tau_a s + 1), torque limit -->
    <general name="motor" joint="rotor" dyntype="filterexact" dynprm="0.0015"
             gainprm="1" biastype="none" ctrlrange="-150 150" forcerange="-150 150"
             delay="0.0005" nsample="50"/>
  </actuator>

  <sensor>
    <jointpos name="rotor_angle" joint="rotor"/>
    <jointpos name="link_angle_rel" joint="sensor"/>
    <torque name="sensor_torque" site="sensor_site"/>
    <actuatorfrc name="motor_torque" actuator="motor"/>
  </sensor>
</mujoco>
