<!-- The hopping monopod of thesis section 4.2 in MuJoCo, sized as fmus/monopod: a 6 kg robot
     on a vertical slide, the IEHA's rod on a prismatic joint below the body (its cylinder is
     fixed to the body; +Y extends the leg), the leg spring (3500 N/m, 20 cm free, no tension)
     from the rod to a light foot, and a soft, heavily damped ground (examples/mujoco/hop.py
     sets the contact's solref to 20 kN/m and 500 N.s/m). The rod joint is driven by the
     actuator "ieha", whose force the IEHA FMU gives at every coupling step. -->
<mujoco model="ieha_monopod">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="1e-4" gravity="0 0 -9.81" integrator="implicitfast"/>
  <visual>
    <global offwidth="640" offheight="480"/>
    <headlight ambient="0.4 0.4 0.4"/>
  </visual>
  <default>
    <joint armature="0" damping="0"/>
    <geom contype="0" conaffinity="0" condim="1"/>
  </default>
  <worldbody>
    <light pos="0 -1 1.5" dir="0 1 -1"/>
    <camera name="side" pos="0 -0.75 0.2" xyaxes="1 0 0 0 0 1"/>
    <geom name="floor" type="plane" size="1 1 0.05" rgba="0.8 0.8 0.8 1"/>
    <!-- Body 5.45 kg (the monopod FMU's 6 kg less the rod and the foot), its reference point
         0.1 m (leg.offset) above the spring's top at Y = 0. -->
    <body name="body" pos="0 0 0">
      <joint name="body_z" type="slide" axis="0 0 1"/>
      <geom name="body" type="box" size="0.06 0.06 0.03" pos="0 0 0.03" mass="5.45" rgba="0.2 0.4 0.8 1"/>
      <geom name="cylinder" type="cylinder" size="0.012 0.05" pos="0 0 -0.05" mass="0" rgba="0.5 0.5 0.5 1"/>
      <!-- The rod, 0.5 kg (the IEHA preset's load.mass), Y along -z, its 4 cm stroke about 0. -->
      <body name="rod" pos="0 0 -0.1">
        <joint name="rod" type="slide" axis="0 0 -1" range="-0.02 0.02"/>
        <geom name="rod" type="cylinder" size="0.004 0.05" pos="0 0 0.05" mass="0.5" rgba="0.7 0.7 0.7 1"/>
        <!-- The foot on the leg spring: its joint is the spring's compression (no tension:
             the lower limit at 0 is the spring's free length, 0.2 m). -->
        <body name="foot" pos="0 0 -0.2">
          <joint name="spring" type="slide" axis="0 0 1" stiffness="3500" springref="0" range="0 0.15"
                 solreflimit="0.002 1"/>
          <geom name="spring" type="capsule" fromto="0 0 0.01 0 0 0.2" size="0.003" mass="0" rgba="0.9 0.6 0.1 1"/>
          <geom name="foot" type="sphere" size="0.01" pos="0 0 0.01" mass="0.05" rgba="0.1 0.1 0.1 1"/>
        </body>
      </body>
    </body>
  </worldbody>
  <contact>
    <!-- The foot's only contact. A constant impedance (solimp 0.5) and direct stiffness and
         damping (negative solref), so that the ground acts as a Kelvin-Voigt spring-damper:
         these values give 20 kN/m in static load (hop.py checks it) and 500 N.s/m (the same
         ratio, 0.025 s). -->
    <pair name="ground" geom1="foot" geom2="floor" condim="1" solref="-66300 -1657.5" solimp="0.5 0.5 0.001 0.5 2"/>
  </contact>
  <actuator>
    <!-- force = ctrl + biasprm[1] * Y: the FMU's rod.force at the step's start and its
         stiffness about it (see hop.py). -->
    <general name="ieha" joint="rod" gainprm="1" biastype="affine" biasprm="0 0 0"/>
  </actuator>
</mujoco>
