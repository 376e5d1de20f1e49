<!-- Direct-drive joint with a compliant cruciform torque sensor (Aghili, Buehler,
     Hollerbach). Rotor hinge on a horizontal axis (y); the link hangs from the
     rotor through the compliant sensor hinge; the 7.2 kg payload sits at an
     adjustable radius below the axis. jtfsim edits this model by name
     (jtfsim/plant/mjcf.py); the values here are the defaults of docs/model.md §2. -->
<mujoco model="jtf_joint">
  <compiler angle="radian" autolimits="true"/>
  <!-- physics step: omega_max * h <= 0.25 for the default sensor stiffness -->
  <option timestep="0.0001" integrator="implicitfast" gravity="0 0 -9.81"/>

  <worldbody>
    <body name="rotor">
      <inertial pos="0 0 0" mass="5.0" diaginertia="0.2 0.2 0.2"/>
      <joint name="rotor" type="hinge" axis="0 1 0" damping="0.5"/>
      <geom name="rotor_geom" type="cylinder" size="0.1 0.03" euler="1.5708 0 0" contype="0" conaffinity="0" mass="0"/>
      <body name="link">
        <!-- theta_sensor = theta_link - theta_rotor; spring-damper = the sensor's compliance -->
        <joint name="sensor" type="hinge" axis="0 1 0" stiffness="2.0e5" damping="8.0"/>
        <site name="sensor_site" pos="0 0 0"/>
        <body name="payload" pos="0 0 -0.3117">
          <inertial pos="0 0 0" mass="7.2" diaginertia="0.001 0.001 0.001"/>
          <geom name="payload_geom" type="sphere" size="0.04" contype="0" conaffinity="0" mass="0"/>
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
