<?xml version="1.0" encoding="UTF-8"?>
<!--
  The single source of truth for the FMU's variables. build.rs reads this file, derives the
  GUID from its content, checks the ModelStructure, and generates the value-reference
  bindings the library is compiled against; the packaged modelDescription.xml is this file
  with the GUID, version and generation date filled in.

  Pressures are gauge pressures (relative to the atmospheric reservoir Ratm), SI units
  throughout; display units (bar, cm, l/min, rpm) are for tools only.

  min/max bound what is physical for a hydraulic actuator and what the solver serves (each
  parameter alone at either bound takes a 1 ms step within a second; docs/robustness.md says
  what each bound protects): a value outside them is refused by fmi2SetReal with a message,
  instead of dividing by a vanishing quantity, overflowing the equations or taking hours.
-->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="ieha"
  guid="@GUID@"
  description="Integrated Electro-Hydraulic Actuator (IEHA): servo micro-valve and carriage, radial micro-pump (averaged, or piston by piston: model.pump), passive distributor (ideal, or dynamic rotary or linear: model.distributor), asymmetric cylinder, energy storage in an accumulator, after the thesis 'Modeling and Optimization of a Highly Integrated Electro-Hydraulic Energy Converter for Robotic Applications' (2013), sections 2.4, 2.6, 3 and 4"
  version="@VERSION@"
  generationTool="ieha-fmu @VERSION@"
  variableNamingConvention="structured"
  numberOfEventIndicators="1">

  <ModelExchange
    modelIdentifier="ieha"
    needsExecutionTool="false"
    completedIntegratorStepNotNeeded="true"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <CoSimulation
    modelIdentifier="ieha"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="true"
    maxOutputDerivativeOrder="1"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="true"/>

  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/><DisplayUnit name="cm" factor="100"/><DisplayUnit name="mm" factor="1000"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="cm/s" factor="100"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="Pa/s"><BaseUnit kg="1" m="-1" s="-3"/><DisplayUnit name="bar/s" factor="1e-5"/></Unit>
    <Unit name="m2"><BaseUnit m="2"/><DisplayUnit name="cm2" factor="1e4"/></Unit>
    <Unit name="m3"><BaseUnit m="3"/><DisplayUnit name="cm3" factor="1e6"/></Unit>
    <Unit name="m3/s"><BaseUnit m="3" s="-1"/><DisplayUnit name="l/min" factor="60000"/><DisplayUnit name="cm3/s" factor="1e6"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/><DisplayUnit name="bar" factor="1e-5"/><DisplayUnit name="MPa" factor="1e-6"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="W"><BaseUnit kg="1" m="2" s="-3"/></Unit>
    <Unit name="J"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="kg"><BaseUnit kg="1"/><DisplayUnit name="g" factor="1000"/></Unit>
    <Unit name="kg/m3"><BaseUnit kg="1" m="-3"/></Unit>
    <Unit name="rad/s"><BaseUnit rad="1" s="-1"/><DisplayUnit name="rpm" factor="9.549296585513721"/></Unit>
    <Unit name="s"><BaseUnit s="1"/><DisplayUnit name="ms" factor="1000"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="m3/(s.Pa)"><BaseUnit kg="-1" m="4" s="1"/></Unit>
    <Unit name="rad"><BaseUnit rad="1"/><DisplayUnit name="deg" factor="57.29577951308232"/></Unit>
    <Unit name="kg.m2"><BaseUnit kg="1" m="2"/><DisplayUnit name="g.cm2" factor="1e7"/></Unit>
    <Unit name="m3/rad"><BaseUnit m="3" rad="-1"/><DisplayUnit name="cm3/rad" factor="1e6"/></Unit>
    <Unit name="N.m.s/rad"><BaseUnit kg="1" m="2" s="-1" rad="-1"/></Unit>
    <Unit name="Pa.s"><BaseUnit kg="1" m="-1" s="-1"/><DisplayUnit name="mPa.s" factor="1000"/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <SimpleType name="Position"><Real quantity="Length" unit="m" displayUnit="cm"/></SimpleType>
    <SimpleType name="Velocity"><Real quantity="Velocity" unit="m/s" displayUnit="cm/s"/></SimpleType>
    <SimpleType name="Acceleration"><Real quantity="Acceleration" unit="m/s2"/></SimpleType>
    <SimpleType name="PressureRate"><Real quantity="PressureRate" unit="Pa/s" displayUnit="bar/s"/></SimpleType>
    <SimpleType name="Area"><Real quantity="Area" unit="m2" displayUnit="cm2"/></SimpleType>
    <SimpleType name="Volume"><Real quantity="Volume" unit="m3" displayUnit="cm3"/></SimpleType>
    <SimpleType name="VolumeFlowRate"><Real quantity="VolumeFlowRate" unit="m3/s" displayUnit="l/min"/></SimpleType>
    <SimpleType name="Pressure"><Real quantity="Pressure" unit="Pa" displayUnit="bar"/></SimpleType>
    <SimpleType name="Force"><Real quantity="Force" unit="N"/></SimpleType>
    <SimpleType name="Power"><Real quantity="Power" unit="W"/></SimpleType>
    <SimpleType name="Energy"><Real quantity="Energy" unit="J"/></SimpleType>
    <SimpleType name="Mass"><Real quantity="Mass" unit="kg"/></SimpleType>
    <SimpleType name="Density"><Real quantity="Density" unit="kg/m3"/></SimpleType>
    <SimpleType name="AngularVelocity"><Real quantity="AngularVelocity" unit="rad/s" displayUnit="rpm"/></SimpleType>
    <SimpleType name="Time"><Real quantity="Time" unit="s" displayUnit="ms"/></SimpleType>
    <SimpleType name="TranslationalDamping"><Real quantity="TranslationalDampingConstant" unit="N.s/m"/></SimpleType>
    <SimpleType name="TranslationalStiffness"><Real quantity="TranslationalSpringConstant" unit="N/m"/></SimpleType>
    <SimpleType name="LeakageCoefficient"><Real quantity="HydraulicConductance" unit="m3/(s.Pa)"/></SimpleType>
    <SimpleType name="Angle"><Real quantity="Angle" unit="rad" displayUnit="deg"/></SimpleType>
    <SimpleType name="MomentOfInertia"><Real quantity="MomentOfInertia" unit="kg.m2"/></SimpleType>
    <SimpleType name="RotaryDisplacement"><Real quantity="RotaryDisplacement" unit="m3/rad" displayUnit="cm3/rad"/></SimpleType>
    <SimpleType name="RotationalDamping"><Real quantity="RotationalDampingConstant" unit="N.m.s/rad"/></SimpleType>
    <SimpleType name="DynamicViscosity"><Real quantity="DynamicViscosity" unit="Pa.s" displayUnit="mPa.s"/></SimpleType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logStatusError" description="Errors: bad arguments, illegal call sequences, rejected values"/>
    <Category name="logStatusWarning" description="Warnings"/>
    <Category name="logStatusDiscard" description="Discarded steps: why and at what time"/>
    <Category name="logStatusFatal" description="Fatal errors"/>
    <Category name="logCalls" description="Every FMI function call with its arguments (debug)"/>
    <Category name="logEvents" description="Mode changes of the instance: initialization, termination, reset, state restore (debug)"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.2" stepSize="1e-3" tolerance="1e-4"/>

  <ModelVariables>
  <!-- 1 -->
  <ScalarVariable name="spool.position" valueReference="1" causality="input" variability="continuous"
      description="Spool position X of the servo micro-valve from its null (the command); the spool stops limit it to +/-carriage.e_max (fmi2SetReal warns beyond them), and +/-1 cm, the largest stops, bounds it. X &lt; 0 drives E &lt; 0, feeds cylinder chamber A and moves the rod towards +Y (Fig. 2.9). Co-Simulation: a first derivative set by fmi2SetRealInputDerivatives makes it a ramp from the communication point on">
    <Real declaredType="Position" start="0.0" min="-0.01" max="0.01"/>
  </ScalarVariable>
  <!-- 2 -->
  <ScalarVariable name="load.force" valueReference="2" causality="input" variability="continuous"
      description="External force Fext on the rod, opposing +Y (2.25). Co-Simulation: a first derivative set by fmi2SetRealInputDerivatives makes it a ramp from the communication point on">
    <Real declaredType="Force" start="0.0"/>
  </ScalarVariable>
  <!-- 3 -->
  <ScalarVariable name="rod.position" valueReference="10" causality="output" variability="continuous" initial="calculated"
      description="Rod position Y from mid-stroke, +Y the direction chamber A pushes (2.25)">
    <Real declaredType="Position" nominal="1e-3"/>
  </ScalarVariable>
  <!-- 4 -->
  <ScalarVariable name="rod.velocity" valueReference="11" causality="output" variability="continuous" initial="calculated"
      description="Rod velocity dY/dt (for Model Exchange, the derivative of rod.position)">
    <Real declaredType="Velocity" derivative="3" nominal="1e-2"/>
  </ScalarVariable>
  <!-- 5 -->
  <ScalarVariable name="rod.force" valueReference="12" causality="output" variability="continuous" initial="calculated"
      description="Hydraulic force on the rod pA*ScylA - pB*ScylB, towards +Y (2.25)">
    <Real declaredType="Force"/>
  </ScalarVariable>
  <!-- 6 -->
  <ScalarVariable name="carriage.eccentricity" valueReference="13" causality="output" variability="continuous" initial="calculated"
      description="Pump eccentricity E, the carriage offset from the shaft; follows spool.position (mechanical feedback)">
    <Real declaredType="Position" nominal="5e-4"/>
  </ScalarVariable>
  <!-- 7 -->
  <ScalarVariable name="carriage.velocity" valueReference="14" causality="output" variability="continuous" initial="calculated"
      description="Eccentricity rate dE/dt (Fig. 2.9b; for Model Exchange, the derivative of carriage.eccentricity)">
    <Real declaredType="Velocity" derivative="6" nominal="0.5"/>
  </ScalarVariable>
  <!-- 8 -->
  <ScalarVariable name="carriage.p_a" valueReference="15" causality="output" variability="continuous" initial="calculated"
      description="Gauge pressure of carriage chamber A (the chamber that pushes E up)">
    <Real declaredType="Pressure" nominal="1e6"/>
  </ScalarVariable>
  <!-- 9 -->
  <ScalarVariable name="carriage.p_b" valueReference="16" causality="output" variability="continuous" initial="calculated"
      description="Gauge pressure of carriage chamber B (the chamber that pushes E down)">
    <Real declaredType="Pressure" nominal="1e6"/>
  </ScalarVariable>
  <!-- 10 -->
  <ScalarVariable name="pump.flow" valueReference="17" causality="output" variability="continuous" initial="calculated"
      description="Flow the micro-pump delivers into its delivery side: |2*N*Sp*E*f| (2.9) for the averaged pump, the sum of the port flows of the pistons for the per-piston one (model.pump = 1); the passive distributor takes it to the chamber the sign of E selects">
    <Real declaredType="VolumeFlowRate"/>
  </ScalarVariable>
  <!-- 11 -->
  <ScalarVariable name="cylinder.p_a" valueReference="18" causality="output" variability="continuous" initial="calculated"
      description="Gauge pressure of cylinder chamber A (area cylinder.area_a, pushes towards +Y)">
    <Real declaredType="Pressure" nominal="1e5"/>
  </ScalarVariable>
  <!-- 12 -->
  <ScalarVariable name="cylinder.p_b" valueReference="19" causality="output" variability="continuous" initial="calculated"
      description="Gauge pressure of cylinder chamber B (area cylinder.area_b, pushes towards -Y)">
    <Real declaredType="Pressure" nominal="1e5"/>
  </ScalarVariable>
  <!-- 13 -->
  <ScalarVariable name="distributor.position" valueReference="20" causality="output" variability="continuous" initial="calculated"
      description="Passive distributor position s: -1 chamber A fed (E &lt; 0), 0 closed, +1 chamber B fed (E &gt; 0). The ideal distributor (model.distributor = 0) switches by sign(E), with the per-piston pump over |E| &lt; 1 % of Emax (reconstructed regularisation), and reads 0 in storage mode; the dynamic one (1, 2) reports its displacement over its stroke (2.23)-(2.24)">
    <Real min="-1" max="1"/>
  </ScalarVariable>
  <!-- 14 -->
  <ScalarVariable name="valve.supply_pressure" valueReference="100" causality="parameter" variability="fixed" initial="exact"
      description="Servo-valve supply pressure Ps, gauge (Table 2.1: 10 bar)">
    <Real declaredType="Pressure" start="1000000.0" min="1e4" max="1e7"/>
  </ScalarVariable>
  <!-- 15 -->
  <ScalarVariable name="valve.radius" valueReference="101" causality="parameter" variability="fixed" initial="exact"
      description="Micro-valve radius r_tig; port width 2*pi*r_tig (Table 2.1: 0.25 cm)">
    <Real declaredType="Position" start="0.0025" min="1e-5" max="1"/>
  </ScalarVariable>
  <!-- 16 -->
  <ScalarVariable name="valve.discharge_coefficient" valueReference="102" causality="parameter" variability="fixed" initial="exact"
      description="Discharge (vena contracta) coefficient C of the valve orifices (Table 2.1: 0.62)">
    <Real start="0.62" min="0.01" max="1"/>
  </ScalarVariable>
  <!-- 17 -->
  <ScalarVariable name="valve.underlap" valueReference="103" causality="parameter" variability="fixed" initial="exact"
      description="Underlap of each spool edge (reconstructed: a zero-lap, zero-leak spool leaves the carriage loop undamped at null; 1 um keeps it stable)">
    <Real declaredType="Position" start="1e-06" min="0" max="1"/>
  </ScalarVariable>
  <!-- 18 -->
  <ScalarVariable name="carriage.mass" valueReference="110" causality="parameter" variability="fixed" initial="exact"
      description="Carriage mass m_carr (Table 2.1: 0.091 kg)">
    <Real declaredType="Mass" start="0.091" min="1e-4" max="1e3"/>
  </ScalarVariable>
  <!-- 19 -->
  <ScalarVariable name="carriage.area" valueReference="111" causality="parameter" variability="fixed" initial="exact"
      description="Active area Scarr of each carriage chamber (Table 2.1: 1.644 cm2)">
    <Real declaredType="Area" start="0.0001644" min="1e-7" max="1"/>
  </ScalarVariable>
  <!-- 20 -->
  <ScalarVariable name="carriage.e_max" valueReference="112" causality="parameter" variability="fixed" initial="exact"
      description="Maximum eccentricity Emax, the carriage and spool stops (Table 2.1: 0.05 cm)">
    <Real declaredType="Position" start="0.0005" min="1e-6" max="0.01"/>
  </ScalarVariable>
  <!-- 21 -->
  <ScalarVariable name="carriage.volume" valueReference="113" causality="parameter" variability="fixed" initial="exact"
      description="Carriage chamber volume Vcarr at E = 0 (Table 2.1: 0.0822 cm3)">
    <Real declaredType="Volume" start="8.22e-08" min="1e-10" max="1"/>
  </ScalarVariable>
  <!-- 22 -->
  <ScalarVariable name="carriage.dead_volume" valueReference="114" causality="parameter" variability="fixed" initial="exact"
      description="Dead volume added to each carriage chamber (reconstructed: Table 2.1 has Vcarr = Scarr*Emax, an empty chamber at the stop)">
    <Real declaredType="Volume" start="1e-08" min="0" max="1"/>
  </ScalarVariable>
  <!-- 23 -->
  <ScalarVariable name="carriage.damping" valueReference="115" causality="parameter" variability="fixed" initial="exact"
      description="Viscous damping of the carriage (not in the thesis)">
    <Real declaredType="TranslationalDamping" start="0.0" min="0" max="1e5"/>
  </ScalarVariable>
  <!-- 24 -->
  <ScalarVariable name="carriage.stop_stiffness" valueReference="116" causality="parameter" variability="fixed" initial="exact"
      description="Stiffness of the carriage stops at +/-Emax (reconstructed hard stop)">
    <Real declaredType="TranslationalStiffness" start="100000000.0" min="0" max="1e11"/>
  </ScalarVariable>
  <!-- 25 -->
  <ScalarVariable name="carriage.stop_damping" valueReference="117" causality="parameter" variability="fixed" initial="exact"
      description="Damping of the carriage stops (reconstructed hard stop)">
    <Real declaredType="TranslationalDamping" start="2000.0" min="0" max="1e5"/>
  </ScalarVariable>
  <!-- 26 -->
  <ScalarVariable name="pump.speed" valueReference="120" causality="parameter" variability="fixed" initial="exact"
      description="Shaft speed omega of the micro-pump (Table 2.1: 3000 rpm)">
    <Real declaredType="AngularVelocity" start="314.1592653589793" min="0" max="1e4"/>
  </ScalarVariable>
  <!-- 27 -->
  <ScalarVariable name="pump.piston_area" valueReference="121" causality="parameter" variability="fixed" initial="exact"
      description="Piston area Sp (Table 2.1: 0.197 cm2, Dp = 5 mm)">
    <Real declaredType="Area" start="1.97e-05" min="1e-8" max="1e-2"/>
  </ScalarVariable>
  <!-- 28 -->
  <ScalarVariable name="pump.supply_pressure" valueReference="122" causality="parameter" variability="fixed" initial="exact"
      description="Pressure Prp of the supply accumulator Rp at the start, gauge (Table 2.1: 1 MPa); it sets the initial fluid volume of Rp and the initial pressure of the pump lines and piston chambers. No effect on the averaged motion (an ideal flow source), only on the shaft power; with the detailed models (model.pump, model.distributor) Rp&#x27;s pressure enters the circuit">
    <Real declaredType="Pressure" start="1000000.0" min="0" max="1e7"/>
  </ScalarVariable>
  <!-- 29 -->
  <ScalarVariable name="cylinder.area_a" valueReference="130" causality="parameter" variability="fixed" initial="exact"
      description="Piston area ScylA of chamber A (Table 2.1: 4.7124 cm2)">
    <Real declaredType="Area" start="0.00047124" min="1e-6" max="1"/>
  </ScalarVariable>
  <!-- 30 -->
  <ScalarVariable name="cylinder.area_b" valueReference="131" causality="parameter" variability="fixed" initial="exact"
      description="Piston area ScylB of chamber B (Table 2.1: 9.6211 cm2)">
    <Real declaredType="Area" start="0.00096211" min="1e-6" max="1"/>
  </ScalarVariable>
  <!-- 31 -->
  <ScalarVariable name="cylinder.stroke" valueReference="132" causality="parameter" variability="fixed" initial="exact"
      description="Cylinder stroke; rod.position spans +/-stroke/2 (Table 2.1: 58 cm)">
    <Real declaredType="Position" start="0.58" min="1e-3" max="10"/>
  </ScalarVariable>
  <!-- 32 -->
  <ScalarVariable name="cylinder.dead_volume" valueReference="133" causality="parameter" variability="fixed" initial="exact"
      description="Dead volume of each cylinder chamber and its line (reconstructed)">
    <Real declaredType="Volume" start="2e-06" min="1e-9" max="1"/>
  </ScalarVariable>
  <!-- 33 -->
  <ScalarVariable name="cylinder.vent_radius" valueReference="134" causality="parameter" variability="fixed" initial="exact"
      description="Radius r_cyl of the orifice venting the unfed chamber to Ratm (2.41; reconstructed value)">
    <Real declaredType="Position" start="0.001" min="1e-6" max="1"/>
  </ScalarVariable>
  <!-- 34 -->
  <ScalarVariable name="cylinder.vent_discharge_coefficient" valueReference="135" causality="parameter" variability="fixed" initial="exact"
      description="Discharge coefficient of the vent orifice (2.41)">
    <Real start="0.62" min="0.01" max="1"/>
  </ScalarVariable>
  <!-- 35 -->
  <ScalarVariable name="cylinder.leakage_coefficient" valueReference="136" causality="parameter" variability="fixed" initial="exact"
      description="Inter-chamber leakage Qf12 = k*(pA - pB) (Fig. 2.7; reconstructed value)">
    <Real declaredType="LeakageCoefficient" start="1e-13" min="0" max="1e-8"/>
  </ScalarVariable>
  <!-- 36 -->
  <ScalarVariable name="cylinder.initial_position" valueReference="137" causality="parameter" variability="fixed" initial="exact"
      description="Rod position at the start, from mid-stroke">
    <Real declaredType="Position" start="0.0"/>
  </ScalarVariable>
  <!-- 37 -->
  <ScalarVariable name="cylinder.stop_stiffness" valueReference="138" causality="parameter" variability="fixed" initial="exact"
      description="Stiffness of the rod end stops (reconstructed hard stop)">
    <Real declaredType="TranslationalStiffness" start="10000000.0" min="0" max="1e11"/>
  </ScalarVariable>
  <!-- 38 -->
  <ScalarVariable name="cylinder.stop_damping" valueReference="139" causality="parameter" variability="fixed" initial="exact"
      description="Damping of the rod end stops (reconstructed hard stop)">
    <Real declaredType="TranslationalDamping" start="2000.0" min="0" max="1e6"/>
  </ScalarVariable>
  <!-- 39 -->
  <ScalarVariable name="fluid.bulk_modulus" valueReference="140" causality="parameter" variability="fixed" initial="exact"
      description="Bulk modulus beta of the oil (Table 2.1: 800 MPa)">
    <Real declaredType="Pressure" start="800000000.0" min="1e6" max="1e10"/>
  </ScalarVariable>
  <!-- 40 -->
  <ScalarVariable name="fluid.density" valueReference="141" causality="parameter" variability="fixed" initial="exact"
      description="Oil density rho (Table 2.1: 850 kg/m3)">
    <Real declaredType="Density" start="850.0" min="500" max="2e4"/>
  </ScalarVariable>
  <!-- 41 -->
  <ScalarVariable name="fluid.transition_pressure" valueReference="142" causality="parameter" variability="fixed" initial="exact"
      description="Pressure drop below which orifices turn laminar (reconstructed; keeps the conductance finite at zero drop)">
    <Real declaredType="Pressure" start="1000.0" min="1" max="1e6"/>
  </ScalarVariable>
  <!-- 42 -->
  <ScalarVariable name="load.mass" valueReference="150" causality="parameter" variability="fixed" initial="exact"
      description="Moving mass m of rod and load (Table 2.1: 10 kg)">
    <Real declaredType="Mass" start="10.0" min="1e-3" max="1e5"/>
  </ScalarVariable>
  <!-- 43 -->
  <ScalarVariable name="load.viscous_friction" valueReference="151" causality="parameter" variability="fixed" initial="exact"
      description="Viscous friction coefficient of the rod (not in the thesis; 0: free load)">
    <Real declaredType="TranslationalDamping" start="0.0" min="0" max="1e6"/>
  </ScalarVariable>
  <!-- 44 -->
  <ScalarVariable name="load.coulomb_friction" valueReference="152" causality="parameter" variability="fixed" initial="exact"
      description="Coulomb friction force of the rod, smoothed as Fc*tanh(v/vc) (not in the thesis; 0: free load)">
    <Real declaredType="Force" start="0.0" min="0" max="1e6"/>
  </ScalarVariable>
  <!-- 45 -->
  <ScalarVariable name="load.coulomb_velocity" valueReference="153" causality="parameter" variability="fixed" initial="exact"
      description="Velocity scale vc of the smoothed Coulomb friction">
    <Real declaredType="Velocity" start="0.001" min="1e-6" max="10"/>
  </ScalarVariable>
  <!-- 46 -->
  <ScalarVariable name="load.wall_position" valueReference="154" causality="parameter" variability="fixed" initial="exact"
      description="Rod position where the load meets a wall on its +Y side (the experiment of Fig. 2.22); beyond the stroke by default: no wall">
    <Real declaredType="Position" start="1.0"/>
  </ScalarVariable>
  <!-- 47 -->
  <ScalarVariable name="load.wall_stiffness" valueReference="155" causality="parameter" variability="fixed" initial="exact"
      description="Stiffness of the spring between load and wall (Fig. 2.22: 5000 N/m; 0: no wall); the contact only pushes">
    <Real declaredType="TranslationalStiffness" start="0.0" min="0" max="1e10"/>
  </ScalarVariable>
  <!-- 48 -->
  <ScalarVariable name="load.wall_damping" valueReference="156" causality="parameter" variability="fixed" initial="exact"
      description="Damping of the spring-damper between load and wall (Fig. 2.22: 20 N.s/m)">
    <Real declaredType="TranslationalDamping" start="0.0" min="0" max="1e6"/>
  </ScalarVariable>
  <!-- 49 -->
  <ScalarVariable name="solver.step" valueReference="160" causality="parameter" variability="fixed" initial="exact"
      description="Internal time grid (5e-8 .. 1e-2 s): the longest internal step; a communication step may span at most 20000 of its intervals. Each communication step is cut into whole grid steps and an exact remainder; a grid step is split into halves where Newton fails or the error estimate exceeds solver.tolerance. With the per-piston pump (model.pump = 1) the grid is at most a quarter of the time a piston orifice takes to cross the inter-channel gap, 0.25*pump.port_angle/pump.speed (0.16 ms by default)">
    <Real declaredType="Time" start="0.001" min="5e-8" max="0.01"/>
  </ScalarVariable>
  <!-- 50 -->
  <ScalarVariable name="solver.tolerance" valueReference="161" causality="parameter" variability="fixed" initial="exact"
      description="Error tolerance of SDIRK2 and SDIRK3 relative to each state's scale (E: e_max, carriage pressures: valve.supply_pressure, rod: 1 mm, 1 cm/s and 1 bar); a grid step is halved (down to 1/64) until its error estimate meets it. 0: no error control, every grid step is one step; otherwise at least 1e-12, below which Newton cannot meet it">
    <Real start="0.001" min="0" max="1"/>
  </ScalarVariable>
  <!-- 51 -->
  <ScalarVariable name="pump.pistons" valueReference="123" causality="parameter" variability="fixed" initial="exact"
      description="Number of pistons N (Table 2.1: 20; the text of Fig. 2.9 implies 10); the per-piston pump (model.pump = 1) needs at least 3 and integrates one chamber per piston">
    <Integer start="20" min="1" max="100"/>
  </ScalarVariable>
  <!-- 52 -->
  <ScalarVariable name="solver.method" valueReference="162" causality="parameter" variability="fixed" initial="exact"
      description="Integration method: 0 = SDIRK2 (L-stable implicit, second order; the default, for the stiff hydraulics), 1 = RK4 (explicit, fourth order; a reference at steps below 5e-8 s), 2 = SDIRK3 (L-stable implicit, third order, three stages a step: more accurate for its cost where the solution is smooth, with longer communication steps)">
    <Integer start="0" min="0" max="2"/>
  </ScalarVariable>
  <!-- 53 -->
  <ScalarVariable name="storage.active" valueReference="5" causality="input" variability="discrete"
      description="Energy storage mode (chapter 4): true = storage (ST = +1): the active distributor holds the cylinder and the pump moves fluid from Ratm into the accumulator Rp; false = normal (ST = -1): the pump draws from Rp and feeds the cylinder">
    <Boolean start="false"/>
  </ScalarVariable>
  <!-- 54 -->
  <ScalarVariable name="der(carriage.velocity)" valueReference="30" causality="local" variability="continuous" initial="calculated"
      description="Carriage acceleration (2.13), the derivative of the state carriage.velocity (Model Exchange)">
    <Real declaredType="Acceleration" derivative="7"/>
  </ScalarVariable>
  <!-- 55 -->
  <ScalarVariable name="der(carriage.p_a)" valueReference="31" causality="local" variability="continuous" initial="calculated"
      description="Pressure rate of carriage chamber A (2.14), the derivative of the state carriage.p_a (Model Exchange)">
    <Real declaredType="PressureRate" derivative="8"/>
  </ScalarVariable>
  <!-- 56 -->
  <ScalarVariable name="der(carriage.p_b)" valueReference="32" causality="local" variability="continuous" initial="calculated"
      description="Pressure rate of carriage chamber B (2.14), the derivative of the state carriage.p_b (Model Exchange)">
    <Real declaredType="PressureRate" derivative="9"/>
  </ScalarVariable>
  <!-- 57 -->
  <ScalarVariable name="der(rod.velocity)" valueReference="33" causality="local" variability="continuous" initial="calculated"
      description="Rod acceleration (2.25), the derivative of the state rod.velocity (Model Exchange)">
    <Real declaredType="Acceleration" derivative="4"/>
  </ScalarVariable>
  <!-- 58 -->
  <ScalarVariable name="der(cylinder.p_a)" valueReference="34" causality="local" variability="continuous" initial="calculated"
      description="Pressure rate of cylinder chamber A (2.26), the derivative of the state cylinder.p_a (Model Exchange)">
    <Real declaredType="PressureRate" derivative="11"/>
  </ScalarVariable>
  <!-- 59 -->
  <ScalarVariable name="der(cylinder.p_b)" valueReference="35" causality="local" variability="continuous" initial="calculated"
      description="Pressure rate of cylinder chamber B (2.26), the derivative of the state cylinder.p_b (Model Exchange)">
    <Real declaredType="PressureRate" derivative="12"/>
  </ScalarVariable>
  <!-- 60 -->
  <ScalarVariable name="load.position" valueReference="3" causality="input" variability="continuous"
      description="Rod position imposed by a host in kinematic load mode (load.mode = 1); read at the start of every communication step (Co-Simulation)">
    <Real declaredType="Position" start="0.0"/>
  </ScalarVariable>
  <!-- 61 -->
  <ScalarVariable name="load.velocity" valueReference="4" causality="input" variability="continuous"
      description="Rod velocity imposed by a host in kinematic load mode (load.mode = 1); the rod moves at it during the communication step, or, given a first derivative by fmi2SetRealInputDerivatives, accelerates at that rate">
    <Real declaredType="Velocity" start="0.0"/>
  </ScalarVariable>
  <!-- 62 -->
  <ScalarVariable name="accumulator.pressure" valueReference="21" causality="output" variability="continuous" initial="calculated"
      description="Gauge pressure of the accumulator Rp, (p + p_atm)*(V0 - Vf)^n = (p0 + p_atm)*V0^n (reconstructed polytropic law)">
    <Real declaredType="Pressure"/>
  </ScalarVariable>
  <!-- 63 -->
  <ScalarVariable name="accumulator.volume" valueReference="22" causality="output" variability="continuous" initial="calculated"
      description="Fluid volume Vf in the accumulator Rp. Once Rp is empty the pump draws from Ratm through a makeup check valve (reconstructed)">
    <Real declaredType="Volume" nominal="1e-4"/>
  </ScalarVariable>
  <!-- 64 -->
  <ScalarVariable name="reservoir.volume" valueReference="23" causality="output" variability="continuous" initial="calculated"
      description="Fluid volume in the atmospheric reservoir Ratm">
    <Real declaredType="Volume" nominal="1e-4"/>
  </ScalarVariable>
  <!-- 65 -->
  <ScalarVariable name="power.shaft" valueReference="24" causality="output" variability="continuous" initial="calculated"
      description="Power into the pump shaft: what the pump puts into the fluid plus pump.friction_power. Averaged pump: |Q|*(p_delivery - p_intake), normal mode p_fed - p_Rp, storage mode p_Rp - 0, p_intake = 0 once Rp is empty and the makeup valve feeds the pump (negative when Rp drives the load); per-piston pump: the sum over the pistons of -p_i*Sp*E*omega*sin(theta_i), the shaft&#x27;s part of each chamber&#x27;s volume rate">
    <Real declaredType="Power"/>
  </ScalarVariable>
  <!-- 66 -->
  <ScalarVariable name="energy.hydraulic" valueReference="27" causality="output" variability="continuous" initial="calculated"
      description="Hydraulic energy into the cylinder since the start (the integral of power.hydraulic)">
    <Real declaredType="Energy" nominal="1"/>
  </ScalarVariable>
  <!-- 67 -->
  <ScalarVariable name="energy.shaft" valueReference="26" causality="output" variability="continuous" initial="calculated"
      description="Energy into the pump shaft since the start (the integral of power.shaft): energy.delivered plus what the pump stored in or took from the gas of Rp">
    <Real declaredType="Energy"/>
  </ScalarVariable>
  <!-- 68 -->
  <ScalarVariable name="power.hydraulic" valueReference="25" causality="output" variability="continuous" initial="calculated"
      description="Hydraulic power into the cylinder through its ports, pA*QA + pB*QB">
    <Real declaredType="Power" derivative="66"/>
  </ScalarVariable>
  <!-- 69 -->
  <ScalarVariable name="energy.dissipated" valueReference="28" causality="output" variability="continuous" initial="calculated"
      description="Energy dissipated since the start in the vent orifice (2.41), the inter-chamber leakage, the relief valves, the load friction, the damping of the wall and the end stops and the piston friction (pump.friction_power); with the detailed models (model.pump, model.distributor) also in the piston ports and leaks, the distributor&#x27;s orifices and gap leak and the damping of its moving part (in kinematic mode the load&#x27;s share is the host&#x27;s)">
    <Real declaredType="Energy" nominal="1"/>
  </ScalarVariable>
  <!-- 70 -->
  <ScalarVariable name="energy.delivered" valueReference="40" causality="local" variability="continuous" initial="calculated"
      description="Energy the pump delivered since the start beyond what the gas of Rp gave it, the integral of der(energy.delivered) (a state of Model Exchange)">
    <Real declaredType="Energy" nominal="1"/>
  </ScalarVariable>
  <!-- 71 -->
  <ScalarVariable name="der(accumulator.volume)" valueReference="41" causality="local" variability="continuous" initial="calculated"
      description="Fluid volume rate of Rp (Model Exchange)">
    <Real declaredType="VolumeFlowRate" derivative="63"/>
  </ScalarVariable>
  <!-- 72 -->
  <ScalarVariable name="der(reservoir.volume)" valueReference="42" causality="local" variability="continuous" initial="calculated"
      description="Fluid volume rate of Ratm (Model Exchange)">
    <Real declaredType="VolumeFlowRate" derivative="64"/>
  </ScalarVariable>
  <!-- 73 -->
  <ScalarVariable name="der(energy.delivered)" valueReference="43" causality="local" variability="continuous" initial="calculated"
      description="Power the pump delivers beyond what the gas of Rp gives it: |Q|*p_fed + pump.friction_power for the averaged pump, power.shaft - p_Rp*d(accumulator.volume)/dt for the detailed models (Model Exchange)">
    <Real declaredType="Power" derivative="70"/>
  </ScalarVariable>
  <!-- 74 -->
  <ScalarVariable name="der(energy.dissipated)" valueReference="44" causality="local" variability="continuous" initial="calculated"
      description="Power dissipated, the rate of energy.dissipated: vent, leakage, relief valves, load friction, wall and end stops, piston friction (Model Exchange)">
    <Real declaredType="Power" derivative="69"/>
  </ScalarVariable>
  <!-- 75 -->
  <ScalarVariable name="accumulator.precharge_pressure" valueReference="170" causality="parameter" variability="fixed" initial="exact"
      description="Precharge pressure p0 of the accumulator Rp, gauge, at zero fluid volume (reconstructed: the thesis&#x27; Tables 4.2 and 4.4 are lost)">
    <Real declaredType="Pressure" start="500000.0" min="0" max="1e7"/>
  </ScalarVariable>
  <!-- 76 -->
  <ScalarVariable name="accumulator.gas_volume" valueReference="171" causality="parameter" variability="fixed" initial="exact"
      description="Gas volume V0 of the accumulator Rp at the precharge pressure (reconstructed)">
    <Real declaredType="Volume" start="0.0001" min="1e-7" max="1"/>
  </ScalarVariable>
  <!-- 77 -->
  <ScalarVariable name="accumulator.polytropic_exponent" valueReference="172" causality="parameter" variability="fixed" initial="exact"
      description="Polytropic exponent n of the gas of Rp (1: isothermal, 1.4: adiabatic nitrogen)">
    <Real start="1.4" min="1" max="2"/>
  </ScalarVariable>
  <!-- 78 -->
  <ScalarVariable name="reservoir.initial_volume" valueReference="173" causality="parameter" variability="fixed" initial="exact"
      description="Fluid volume in the atmospheric reservoir Ratm at the start (reconstructed)">
    <Real declaredType="Volume" start="0.0005" min="0" max="1"/>
  </ScalarVariable>
  <!-- 79 -->
  <ScalarVariable name="fluid.atmospheric_pressure" valueReference="174" causality="parameter" variability="fixed" initial="exact"
      description="Absolute atmospheric pressure, for the gas law of Rp and the cavitation law of the chambers (all other pressures are gauge)">
    <Real declaredType="Pressure" start="101325.0" min="1e4" max="1e6"/>
  </ScalarVariable>
  <!-- 80 -->
  <ScalarVariable name="load.mode" valueReference="157" causality="parameter" variability="fixed" initial="exact"
      description="Who owns the rod&#x27;s motion: 0 = mass (the FMU integrates load.mass under rod.force, load.force, friction and contacts), 1 = kinematic (a host imposes load.position and load.velocity at every communication step and reads rod.force; Co-Simulation only)">
    <Integer start="0" min="0" max="1"/>
  </ScalarVariable>
  <!-- 81 -->
  <ScalarVariable name="model.pump" valueReference="165" causality="parameter" variability="fixed" initial="exact"
      description="Pump model: 0 = averaged (the default; the flow source 2*N*Sp*E*f of the thesis&#x27; Simulink model (2.9), with the piston friction of chapter 3 by its reduced mean law), 1 = pistons (the SimHydraulics model, 2.6.2: N pistons with their own compressible chambers, ports (2.42)-(2.46), annular leakage (3.2), friction balance (3.5)-(3.22) and force on the carriage (2.22), (2.48)-(2.49), and the pump lines muPA, muPB; much slower: about 0.2x real time with 20 pistons, 0.6x with 10). FMI 2.0's Model Exchange refuses 1 (fmi2ExitInitializationMode: its XML fixes the states); FMI 3.0's integrates its states">
    <Integer start="0" min="0" max="1"/>
  </ScalarVariable>
  <!-- 82 -->
  <ScalarVariable name="model.distributor" valueReference="166" causality="parameter" variability="fixed" initial="exact"
      description="Passive distributor model: 0 = ideal (the default; switched by sign(E), Fig. 2.7), 1 = rotary butterfly (2.6.3.2, the prototype) moved by the pressure difference of the pump lines (2.23)-(2.24), 2 = linear spool of 8 mm diameter (2.6.3.1) with the same characteristics (reconstructed: same swept volume, mass, damping and stops scaled so that it moves like the butterfly). 1 and 2 add the pump lines; FMI 2.0's Model Exchange refuses them (fmi2ExitInitializationMode: its XML fixes the states), FMI 3.0's integrates their states">
    <Integer start="0" min="0" max="2"/>
  </ScalarVariable>
  <!-- 83 -->
  <ScalarVariable name="distributor.opening_law" valueReference="194" causality="parameter" variability="fixed" initial="exact"
      description="Shape of the six orifices of the passive distributor (used by model.distributor = 1, 2, and by the regularised ideal switch of the per-piston pump): 0 = circular, a hole sliding over a hole (2.59)-(2.64) (the default; reconstructed: the overlap grows linearly over the stroke), 1 = rectangular (2.58), (2.65), 2 = triangular (2.66)-(2.68) (reconstructed: the area ratio is the square of the height ratio)">
    <Integer start="0" min="0" max="2"/>
  </ScalarVariable>
  <!-- 84 -->
  <ScalarVariable name="distributor.inertia" valueReference="190" causality="parameter" variability="fixed" initial="exact"
      description="Moment of inertia I_pd of the rotary butterfly (2.24) (reconstructed: a steel rotor of 20 mm diameter and 10 mm length). The linear spool (model.distributor = 2) follows with the mass I_pd*(S/D_pd)^2 for its 8 mm bore S">
    <Real declaredType="MomentOfInertia" start="1.2e-06" min="1e-10" max="1"/>
  </ScalarVariable>
  <!-- 85 -->
  <ScalarVariable name="distributor.displacement" valueReference="191" causality="parameter" variability="fixed" initial="exact"
      description="Displacement D_pd of the butterfly (2.24): its torque per pressure difference of the pump lines, and the volume it takes from one line and gives to the other per radian (reconstructed: the 20 ms switch of Fig. 2.20). The linear spool keeps the same swept volume over its stroke">
    <Real declaredType="RotaryDisplacement" start="7.5e-07" min="1e-10" max="1e-3"/>
  </ScalarVariable>
  <!-- 86 -->
  <ScalarVariable name="distributor.damping" valueReference="192" causality="parameter" variability="fixed" initial="exact"
      description="Viscous damping of the butterfly (reconstructed: shear in a 10 um clearance; the thesis neglects friction); the linear spool&#x27;s damping follows">
    <Real declaredType="RotationalDamping" start="0.00014" min="0" max="1"/>
  </ScalarVariable>
  <!-- 87 -->
  <ScalarVariable name="distributor.area" valueReference="193" causality="parameter" variability="fixed" initial="exact"
      description="Area of each of the six orifices of the passive distributor when fully open (reconstructed: a 3.57 mm hole, 0.04 bar at the full pump flow); also the area of the active distributor&#x27;s orifices in storage mode with the detailed models (model.pump, model.distributor)">
    <Real declaredType="Area" start="1e-05" min="1e-9" max="1"/>
  </ScalarVariable>
  <!-- 88 -->
  <ScalarVariable name="pump.port_angle" valueReference="180" causality="parameter" variability="fixed" initial="exact"
      description="Angle theta_pO of a piston&#x27;s orifice on the pintle, (2.42)-(2.46) (reconstructed: 0.2 rad); per-piston pump only. It bounds the internal step (see solver.step)">
    <Real declaredType="Angle" start="0.2" min="0.02" max="1"/>
  </ScalarVariable>
  <!-- 89 -->
  <ScalarVariable name="pump.gap_angle" valueReference="181" causality="parameter" variability="fixed" initial="exact"
      description="Angle theta_g of the inter-channel gaps of the pintle at theta = 0 and pi, (2.43)-(2.44) (the thesis: equal to pump.port_angle, Fig. 2.21); a wider gap closes both ports around the dead centres. Must lie between pump.port_angle and 1 rad; per-piston pump only">
    <Real declaredType="Angle" start="0.2" min="0.02" max="1"/>
  </ScalarVariable>
  <!-- 90 -->
  <ScalarVariable name="pump.port_area" valueReference="182" causality="parameter" variability="fixed" initial="exact"
      description="Area of a fully open piston orifice (reconstructed: 1 mm diameter); each open port is an orifice (2.10) with the discharge coefficient 0.62. Per-piston pump only">
    <Real declaredType="Area" start="7.853981633974482e-07" min="1e-10" max="1"/>
  </ScalarVariable>
  <!-- 91 -->
  <ScalarVariable name="pump.dead_volume" valueReference="183" causality="parameter" variability="fixed" initial="exact"
      description="Dead volume of each piston chamber, left at the inner dead centre (reconstructed: Sp times the 0.8 mm of dead length that chapter 3&#x27;s carriage radius of 7.5 mm leaves). Per-piston pump only">
    <Real declaredType="Volume" start="1.576e-08" min="1e-11" max="1"/>
  </ScalarVariable>
  <!-- 92 -->
  <ScalarVariable name="pump.piston_mass" valueReference="184" causality="parameter" variability="fixed" initial="exact"
      description="Piston mass m_p (Table 2.1: 0.45 g): the centrifugal and inertia forces in the friction balance (3.8)-(3.10), and with the per-piston pump the pistons&#x27; force and added mass on the carriage (2.22), (2.48)-(2.49)">
    <Real declaredType="Mass" start="0.00045" min="0" max="1e3"/>
  </ScalarVariable>
  <!-- 93 -->
  <ScalarVariable name="pump.line_volume" valueReference="185" causality="parameter" variability="fixed" initial="exact"
      description="Volume of each pump line muPA, muPB between the pump and the passive distributor (reconstructed: 0.5 cm3); only the detailed models (model.pump = 1 or model.distributor != 0) have the lines">
    <Real declaredType="Volume" start="5e-07" min="1e-10" max="1"/>
  </ScalarVariable>
  <!-- 94 -->
  <ScalarVariable name="pump.clearance" valueReference="186" causality="parameter" variability="fixed" initial="exact"
      description="Radial clearance cl between a piston and its rotor slot (chapter 3: 10 um): the annular leak (3.2) of the per-piston pump, the piston tilt (3.1) of the friction balance, and the gap of the distributor&#x27;s leak (3.4) between the pump lines of the detailed models">
    <Real declaredType="Position" start="1e-05" min="1e-7" max="1e-3"/>
  </ScalarVariable>
  <!-- 95 -->
  <ScalarVariable name="pump.piston_length" valueReference="187" causality="parameter" variability="fixed" initial="exact"
      description="Piston length lp (Table 2.1: 0.27 cm): the leak passage length (3.2) (reconstructed passage law of Fig. 3.3) and the friction balance (3.3); must exceed the stroke 2*carriage.e_max">
    <Real declaredType="Position" start="0.0027" min="1e-4" max="1"/>
  </ScalarVariable>
  <!-- 96 -->
  <ScalarVariable name="pump.friction_coefficient" valueReference="188" causality="parameter" variability="fixed" initial="exact"
      description="Piston-rotor friction coefficient mu_pr (chapter 3: 0.1) of the slot reactions (3.12)-(3.13); must lie below 1">
    <Real start="0.1" min="0" max="0.99"/>
  </ScalarVariable>
  <!-- 97 -->
  <ScalarVariable name="fluid.viscosity" valueReference="143" causality="parameter" variability="fixed" initial="exact"
      description="Dynamic viscosity mu of the oil (not in the thesis; 0.0208 Pa.s derived from the volumetric efficiency of Fig. 3.4): the laminar leaks past the pistons (3.2) and through the distributor&#x27;s gap (3.4)">
    <Real declaredType="DynamicViscosity" start="0.0208" min="1e-5" max="10"/>
  </ScalarVariable>
  <!-- 98 -->
  <ScalarVariable name="fluid.air_fraction" valueReference="144" causality="parameter" variability="fixed" initial="exact"
      description="Volume fraction of undissolved air at atmospheric pressure (reconstructed, 1e-6): the cavitation law that keeps a chamber pulled open, a trapped piston or a pump line above vacuum; must lie below 0.1">
    <Real start="1e-06" min="0" max="0.05"/>
  </ScalarVariable>
  <!-- 99 -->
  <ScalarVariable name="cylinder.relief_pressure" valueReference="200" causality="parameter" variability="fixed" initial="exact"
      description="Cracking pressure of the relief valve from each cylinder chamber to Ratm, gauge (reconstructed: 100 bar; the thesis has none): without it a rod held at an end stop or a wall by the pump would build pressure without bound">
    <Real declaredType="Pressure" start="10000000.0" min="0" max="1e8"/>
  </ScalarVariable>
  <!-- 100 -->
  <ScalarVariable name="pump.leakage" valueReference="50" causality="output" variability="continuous" initial="calculated"
      description="Leak past the pistons into the pump case (Ratm), the sum over the pistons of the laminar annular flow (3.2) at each chamber&#x27;s pressure and passage length (reconstructed passage law, Fig. 3.3); 0 for the averaged pump, which has no piston chambers">
    <Real declaredType="VolumeFlowRate"/>
  </ScalarVariable>
  <!-- 101 -->
  <ScalarVariable name="pump.piston_pressure" valueReference="51" causality="output" variability="continuous" initial="calculated"
      description="Gauge pressure in the chamber of piston 0 (the piston at the shaft angle omega*t) of the per-piston pump; for the averaged pump, the pressure of the pump side that piston&#x27;s port would be open to: side A while sin(omega*t) &gt; 0, side B otherwise (reconstructed)">
    <Real declaredType="Pressure"/>
  </ScalarVariable>
  <!-- 102 -->
  <ScalarVariable name="pump.friction_power" valueReference="52" causality="output" variability="continuous" initial="calculated"
      description="Piston-rotor friction power (3.22)-(3.23) of chapter 3: for the averaged pump the reduced mean law fitted to the full balance (reconstructed fit) at the delivery and intake pressures, for the per-piston pump the force balance of every piston at its chamber pressure. Part of power.shaft and of energy.dissipated">
    <Real declaredType="Power"/>
  </ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <!-- Dependencies name the knowns an unknown depends on directly: inputs and, for Model
         Exchange, the continuous states. No output depends on a continuous input directly, in
         any configuration: only storage.active switches the circuit at once. The state
         dependencies are those of the averaged model with the ideal distributor, the only one
         Model Exchange runs (fmi2ExitInitializationMode refuses model.pump != 0 and
         model.distributor != 0 there): the states of the pistons, the pump lines and the
         dynamic distributor are internal to Co-Simulation, where they are not knowns. -->
    <Outputs>
      <Unknown index="3" dependencies="3"/> <!-- rod.position -->
      <Unknown index="4" dependencies="4"/> <!-- rod.velocity -->
      <Unknown index="5" dependencies="11 12"/> <!-- rod.force -->
      <Unknown index="6" dependencies="6"/> <!-- carriage.eccentricity -->
      <Unknown index="7" dependencies="7"/> <!-- carriage.velocity -->
      <Unknown index="8" dependencies="8"/> <!-- carriage.p_a -->
      <Unknown index="9" dependencies="9"/> <!-- carriage.p_b -->
      <Unknown index="10" dependencies="6"/> <!-- pump.flow -->
      <Unknown index="11" dependencies="11"/> <!-- cylinder.p_a -->
      <Unknown index="12" dependencies="12"/> <!-- cylinder.p_b -->
      <Unknown index="13" dependencies="6 53"/> <!-- distributor.position -->
      <Unknown index="62" dependencies="63"/> <!-- accumulator.pressure -->
      <Unknown index="63" dependencies="63"/> <!-- accumulator.volume -->
      <Unknown index="64" dependencies="64"/> <!-- reservoir.volume -->
      <Unknown index="65" dependencies="6 11 12 53 63"/> <!-- power.shaft -->
      <Unknown index="66" dependencies="66"/> <!-- energy.hydraulic -->
      <Unknown index="67" dependencies="63 70"/> <!-- energy.shaft -->
      <Unknown index="68" dependencies="6 11 12 53"/> <!-- power.hydraulic -->
      <Unknown index="69" dependencies="69"/> <!-- energy.dissipated -->
      <Unknown index="100" dependencies=""/> <!-- pump.leakage: 0 for the averaged pump -->
      <Unknown index="101" dependencies="6 11 12 53 63"/> <!-- pump.piston_pressure -->
      <Unknown index="102" dependencies="6 11 12 53 63"/> <!-- pump.friction_power -->
    </Outputs>
    <!-- The continuous states, in this order: E, dE/dt, carriage pA, pB, Y, dY/dt, cylinder pA, pB,
         then the fluid volumes of Rp and Ratm and the energies delivered, hydraulic, dissipated. -->
    <Derivatives>
      <Unknown index="7" dependencies="7"/> <!-- carriage.velocity -->
      <Unknown index="54" dependencies="6 7 8 9"/> <!-- der(carriage.velocity) -->
      <Unknown index="55" dependencies="1 6 7 8"/> <!-- der(carriage.p_a) -->
      <Unknown index="56" dependencies="1 6 7 9"/> <!-- der(carriage.p_b) -->
      <Unknown index="4" dependencies="4"/> <!-- rod.velocity -->
      <Unknown index="57" dependencies="2 3 4 11 12"/> <!-- der(rod.velocity) -->
      <Unknown index="58" dependencies="3 4 6 11 12 53"/> <!-- der(cylinder.p_a) -->
      <Unknown index="59" dependencies="3 4 6 11 12 53"/> <!-- der(cylinder.p_b) -->
      <Unknown index="71" dependencies="6 53 63"/> <!-- der(accumulator.volume): 63 for the makeup valve -->
      <Unknown index="72" dependencies="6 11 12 53 63"/> <!-- der(reservoir.volume): 63 for the makeup valve -->
      <Unknown index="73" dependencies="6 11 12 53 63"/> <!-- der(energy.delivered): the friction sees p_Rp -->
      <Unknown index="68" dependencies="6 11 12 53"/> <!-- power.hydraulic -->
      <Unknown index="74" dependencies="3 4 6 11 12 53 63"/> <!-- der(energy.dissipated): 3 for the wall and the stops, 63 for the friction -->
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="36 60 80"/> <!-- rod.position -->
      <Unknown index="4" dependencies="61 80"/> <!-- rod.velocity -->
      <Unknown index="5" dependencies=""/> <!-- rod.force -->
      <Unknown index="6" dependencies=""/> <!-- carriage.eccentricity -->
      <Unknown index="7" dependencies=""/> <!-- carriage.velocity -->
      <Unknown index="8" dependencies="14"/> <!-- carriage.p_a -->
      <Unknown index="9" dependencies="14"/> <!-- carriage.p_b -->
      <Unknown index="10" dependencies=""/> <!-- pump.flow -->
      <Unknown index="11" dependencies=""/> <!-- cylinder.p_a -->
      <Unknown index="12" dependencies=""/> <!-- cylinder.p_b -->
      <Unknown index="13" dependencies=""/> <!-- distributor.position -->
      <Unknown index="54"/> <!-- der(carriage.velocity): depends on the parameters and inputs -->
      <Unknown index="55"/> <!-- der(carriage.p_a): depends on the parameters and inputs -->
      <Unknown index="56"/> <!-- der(carriage.p_b): depends on the parameters and inputs -->
      <Unknown index="57"/> <!-- der(rod.velocity): depends on the parameters and inputs -->
      <Unknown index="58"/> <!-- der(cylinder.p_a): depends on the parameters and inputs -->
      <Unknown index="59"/> <!-- der(cylinder.p_b): depends on the parameters and inputs -->
      <Unknown index="62" dependencies="28"/> <!-- accumulator.pressure -->
      <Unknown index="63" dependencies="28 75 76 77 79"/> <!-- accumulator.volume -->
      <Unknown index="64" dependencies="78"/> <!-- reservoir.volume -->
      <Unknown index="65" dependencies=""/> <!-- power.shaft -->
      <Unknown index="66" dependencies=""/> <!-- energy.hydraulic -->
      <Unknown index="67" dependencies=""/> <!-- energy.shaft -->
      <Unknown index="68" dependencies=""/> <!-- power.hydraulic -->
      <Unknown index="69" dependencies=""/> <!-- energy.dissipated -->
      <Unknown index="70" dependencies=""/> <!-- energy.delivered -->
      <Unknown index="71"/> <!-- der(accumulator.volume): depends on the parameters and inputs -->
      <Unknown index="72"/> <!-- der(reservoir.volume): depends on the parameters and inputs -->
      <Unknown index="73"/> <!-- der(energy.delivered): depends on the parameters and inputs -->
      <Unknown index="74"/> <!-- der(energy.dissipated): depends on the parameters and inputs -->
      <Unknown index="100"/> <!-- pump.leakage: the per-piston pump's chambers start at Rp's pressure and leak at once -->
      <Unknown index="101"/> <!-- pump.piston_pressure: piston 0's chamber, or a side of the averaged pump -->
      <Unknown index="102" dependencies=""/> <!-- pump.friction_power: 0 at E = 0, where no piston slides -->
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
