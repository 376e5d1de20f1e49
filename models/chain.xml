<!-- The scene of a planar serial chain of this testbed's joints (rotor, compliant cruciform
     torque sensor, actuator with lag and delay), each joint's motor carried at the end of the
     previous link. jtfsim/plant/mjcf.py places the joint units and links into it from the
     scenario's `mechanism: {type: chain}` (docs/model.md §10).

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

    <!-- the joint units and links are placed here by jtfsim/plant/mjcf.py, one per mechanism.links entry -->
  </worldbody>

</mujoco>
