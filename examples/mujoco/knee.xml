<!-- The knee of the biped of thesis section 4.3 in MuJoCo, sized as examples/biped_knee.py:
     the thigh held vertical, the shank and foot (1.0 kg, 0.158 kg.m of mass moment, 0.034
     kg.m2 about the knee) on a hinge, flexion positive, the extension stop at 0. The rod
     drives the knee through the slider-crank of biped_knee.py (knee.py sets the actuator's
     gear to the moment arm at every coupling step). The equality "lock" holds the knee in
     stance. -->
<mujoco model="ieha_knee">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="1e-4" gravity="0 0 -9.81" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.4 0.4 0.4"/>
  </visual>
  <default>
    <geom contype="0" conaffinity="0"/>
  </default>
  <worldbody>
    <light pos="0 -1 1.5" dir="0 1 -1"/>
    <camera name="side" pos="0 -1.2 0.45" xyaxes="1 0 0 0 0 1"/>
    <geom name="thigh" type="capsule" fromto="0 0 0.5 0 0 0.9" size="0.03" rgba="0.2 0.4 0.8 1"/>
    <body name="shank" pos="0 0 0.5">
      <joint name="knee" type="hinge" axis="0 1 0" range="0 1.8" solreflimit="0.002 1"/>
      <!-- Centre of mass 0.158 m below the knee; 0.034 - 1.0 * 0.158^2 about it. -->
      <inertial pos="0 0 -0.158" mass="1.0" diaginertia="0.00904 0.00904 0.001"/>
      <geom name="shank" type="capsule" fromto="0 0 0 0 0 -0.25" size="0.02" rgba="0.7 0.7 0.7 1"/>
      <geom name="foot" type="box" pos="0.04 0 -0.27" size="0.07 0.03 0.015" rgba="0.1 0.1 0.1 1"/>
    </body>
  </worldbody>
  <equality>
    <joint name="lock" joint1="knee" polycoef="0 0 0 0 0" active="false" solref="0.002 1"/>
  </equality>
  <actuator>
    <!-- force = ctrl + biasprm[1] * gear q + biasprm[2] * gear qdot, torque = gear * force. -->
    <general name="ieha" joint="knee" gainprm="1" biastype="affine" biasprm="0 0 0"/>
  </actuator>
</mujoco>
