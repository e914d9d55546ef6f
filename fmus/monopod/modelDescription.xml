<?xml version="1.0" encoding="UTF-8"?>
<!--
  The hopping monopod of thesis section 4.2 (Tables 4.1-4.2 are lost; sized in
  presets/README.md, "monopod_leg"), as a second FMU on the generic FMI layer
  fmi_export::fmi2.
  This file is the single source of truth: fmus/monopod/build.rs generates the Rust variable
  table, one enum per FMI type and the GUID (a SHA-256 of this text, filled in for @GUID@)
  from it, so a variable without a binding in src/lib.rs does not compile.

  Frame: z up, ground at z = 0. rod.position Y is the IEHA's rod (+Y extends the leg, towards
  the foot); the spring's top is at body.height - leg.offset - Y, the foot below it at the
  spring's length. The spring force is what the IEHA gets as load.force (it opposes +Y).
-->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="monopod"
  guid="@GUID@"
  description="Hopping monopod (thesis 4.2): body mass, leg spring in series with the IEHA's rod, massless foot on a unilateral spring-damper ground, and a phase-based hop controller giving the IEHA's spool and storage commands"
  version="@VERSION@"
  generationTool="ieha-fmu fmus/monopod (Rust, fmi_export::fmi2)"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="monopod"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously="false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="true"
    canGetAndSetFMUstate="true"
    canSerializeFMUstate="true"
    providesDirectionalDerivative="false"/>

  <UnitDefinitions>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="J"><BaseUnit kg="1" m="2" s="-2"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/><DisplayUnit name="bar" factor="1e-5"/></Unit>
  </UnitDefinitions>

  <LogCategories>
    <Category name="logStatusError"/>
    <Category name="logStatusWarning"/>
    <Category name="logStatusDiscard"/>
    <Category name="logStatusFatal"/>
    <Category name="logCalls"/>
    <Category name="logEvents"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="3" stepSize="0.001"/>

  <ModelVariables>
    <!-- 1 --> <ScalarVariable name="body.mass" valueReference="0" causality="parameter" variability="fixed" description="Body mass M, with the IEHA's cylinder fixed to it (presets/README.md: 6 kg)"><Real unit="kg" start="6" min="0.01"/></ScalarVariable>
    <!-- 2 --> <ScalarVariable name="gravity" valueReference="1" causality="parameter" variability="fixed" description="Gravitational acceleration g"><Real unit="m/s2" start="9.81" min="0"/></ScalarVariable>
    <!-- 3 --> <ScalarVariable name="leg.stiffness" valueReference="2" causality="parameter" variability="fixed" description="Leg spring k, in series with the actuator (presets/README.md: 3500 N/m, stance pi sqrt(M/k) = 130 ms)"><Real unit="N/m" start="3500" min="1"/></ScalarVariable>
    <!-- 4 --> <ScalarVariable name="leg.rest_length" valueReference="3" causality="parameter" variability="fixed" description="Free length l0 of the leg spring"><Real unit="m" start="0.2" min="0.001"/></ScalarVariable>
    <!-- 5 --> <ScalarVariable name="leg.offset" valueReference="4" causality="parameter" variability="fixed" description="Height of the body's reference point above the spring's top at rod.position = 0"><Real unit="m" start="0.1"/></ScalarVariable>
    <!-- 6 --> <ScalarVariable name="contact.stiffness" valueReference="5" causality="parameter" variability="fixed" description="Ground spring k_c (Kelvin-Voigt, unilateral; reconstructed: a soft ground, 3 mm under the body's weight)"><Real unit="N/m" start="20000" min="1"/></ScalarVariable>
    <!-- 7 --> <ScalarVariable name="contact.damping" valueReference="6" causality="parameter" variability="fixed" description="Ground damper c_c in parallel with k_c, 'high damping' (reconstructed: 28 % of the energy of a 6 cm hop is lost per hop, what the 5 mm push of presets/README.md gives back)"><Real unit="N.s/m" start="500" min="0"/></ScalarVariable>
    <!-- 8 --> <ScalarVariable name="body.initial_height" valueReference="7" causality="parameter" variability="fixed" description="Body height at the start (default: the foot 6 cm above the ground with the spring free and rod.position = 0)"><Real unit="m" start="0.36"/></ScalarVariable>
    <!-- 9 --> <ScalarVariable name="body.initial_velocity" valueReference="8" causality="parameter" variability="fixed" description="Body velocity at the start, positive up"><Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 10 --> <ScalarVariable name="solver.step" valueReference="9" causality="parameter" variability="fixed" description="Fixed internal step: velocity Verlet for the body, the exact solution of the linear foot-ground equation for the massless foot"><Real unit="s" start="0.0001" min="1e-7" max="0.01"/></ScalarVariable>
    <!-- 11 --> <ScalarVariable name="controller.mode" valueReference="0" causality="parameter" variability="fixed" description="Hop controller: 0 = passive (actuator held: storage.active with the spool at 0), 1 = normal (push in stance, retract in flight), 2 = storage strategy (normal, plus charging Rp in storage mode in the inactive flight phase)"><Integer start="1" min="0" max="2"/></ScalarVariable>
    <!-- 12 --> <ScalarVariable name="controller.spool" valueReference="10" causality="parameter" variability="fixed" description="Spool command magnitude of push, retraction and charge (0.95 Emax of Table 2.1)"><Real unit="m" start="0.000475" min="0"/></ScalarVariable>
    <!-- 13 --> <ScalarVariable name="controller.hold_spool" valueReference="11" causality="parameter" variability="fixed" description="Spool that holds the pushed rod under the spring in normal mode: it feeds only the cylinder's leakage (presets/README.md, x_hold)"><Real unit="m" start="4e-9" min="0"/></ScalarVariable>
    <!-- 14 --> <ScalarVariable name="controller.push" valueReference="12" causality="parameter" variability="fixed" description="Rod travel of the push at maximum compression, and of the retraction in flight"><Real unit="m" start="0.005" min="0"/></ScalarVariable>
    <!-- 15 --> <ScalarVariable name="controller.ramp" valueReference="13" causality="parameter" variability="fixed" description="Duration of a smootherstep spool ramp (4 periods of the preset's oil column)"><Real unit="s" start="0.0125" min="0.0001"/></ScalarVariable>
    <!-- 16 --> <ScalarVariable name="controller.charge_pressure" valueReference="14" causality="parameter" variability="fixed" description="Storage strategy: Rp is charged in flight while accumulator.pressure is below this (Fig. 4.11: 29 bar)"><Real unit="Pa" displayUnit="bar" start="2900000" min="0"/></ScalarVariable>
    <!-- 17 --> <ScalarVariable name="rod.position" valueReference="15" causality="input" variability="continuous" description="IEHA rod position Y (its rod.position): +Y extends the leg, compressing the spring"><Real unit="m" start="0"/></ScalarVariable>
    <!-- 18 --> <ScalarVariable name="rod.velocity" valueReference="16" causality="input" variability="continuous" description="IEHA rod velocity dY/dt (its rod.velocity); the rod moves linearly over a communication step"><Real unit="m/s" start="0"/></ScalarVariable>
    <!-- 19 --> <ScalarVariable name="accumulator.pressure" valueReference="17" causality="input" variability="continuous" description="IEHA accumulator Rp pressure (gauge), for the storage strategy"><Real unit="Pa" displayUnit="bar" start="2900000"/></ScalarVariable>
    <!-- 20 --> <ScalarVariable name="body.height" valueReference="18" causality="output" variability="continuous" initial="calculated" description="Height of the body's reference point above the ground"><Real unit="m"/></ScalarVariable>
    <!-- 21 --> <ScalarVariable name="body.velocity" valueReference="19" causality="output" variability="continuous" initial="calculated" description="Body velocity, positive up"><Real unit="m/s"/></ScalarVariable>
    <!-- 22 --> <ScalarVariable name="spring.length" valueReference="20" causality="output" variability="continuous" initial="calculated" description="Length of the leg spring"><Real unit="m"/></ScalarVariable>
    <!-- 23 --> <ScalarVariable name="spring.force" valueReference="21" causality="output" variability="continuous" initial="calculated" description="Compression force of the leg spring, to the IEHA's load.force (opposing +Y)"><Real unit="N"/></ScalarVariable>
    <!-- 24 --> <ScalarVariable name="contact.force" valueReference="22" causality="output" variability="continuous" initial="calculated" description="Ground reaction on the foot (zero in flight; equal to spring.force: the foot is massless)"><Real unit="N"/></ScalarVariable>
    <!-- 25 --> <ScalarVariable name="contact.penetration" valueReference="23" causality="output" variability="continuous" initial="calculated" description="Depth of the ground's deformation under the foot (it recovers with c_c/k_c after take-off)"><Real unit="m"/></ScalarVariable>
    <!-- 26 --> <ScalarVariable name="foot.height" valueReference="24" causality="output" variability="continuous" initial="calculated" description="Height of the foot (negative in contact: on the deformed ground)"><Real unit="m"/></ScalarVariable>
    <!-- 27 --> <ScalarVariable name="energy.mechanical" valueReference="25" causality="output" variability="continuous" initial="calculated" description="M g z + M v^2/2 + the energies of the leg spring and the ground spring"><Real unit="J"/></ScalarVariable>
    <!-- 28 --> <ScalarVariable name="spool.position" valueReference="26" causality="output" variability="continuous" initial="calculated" description="The controller's spool command, to the IEHA's spool.position"><Real unit="m"/></ScalarVariable>
    <!-- 29 --> <ScalarVariable name="storage.active" valueReference="0" causality="output" variability="discrete" initial="calculated" description="The controller's storage command, to the IEHA's storage.active"><Boolean/></ScalarVariable>
    <!-- 30 --> <ScalarVariable name="contact.active" valueReference="1" causality="output" variability="discrete" initial="calculated" description="The foot is on the ground (spring compressed)"><Boolean/></ScalarVariable>
    <!-- 31 --> <ScalarVariable name="controller.phase" valueReference="1" causality="output" variability="discrete" initial="calculated" description="Hop phase: 0 flight, 1 stance going down, 2 push, 3 hold, 4 spool over (held), 5 retract, 6 idle, 7 charge"><Integer/></ScalarVariable>
    <!-- 32 --> <ScalarVariable name="hop.count" valueReference="2" causality="output" variability="discrete" initial="calculated" description="Number of touchdowns since the start"><Integer/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <!-- Outputs are computed from the states at the end of each step (the rod motion it used
         included), never from the inputs directly: no algebraic loop through this FMU. -->
    <Outputs>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="22" dependencies=""/>
      <Unknown index="23" dependencies=""/>
      <Unknown index="24" dependencies=""/>
      <Unknown index="25" dependencies=""/>
      <Unknown index="26" dependencies=""/>
      <Unknown index="27" dependencies=""/>
      <Unknown index="28" dependencies=""/>
      <Unknown index="29" dependencies=""/>
      <Unknown index="30" dependencies=""/>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
      <Unknown index="24"/>
      <Unknown index="25"/>
      <Unknown index="26"/>
      <Unknown index="27"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
      <Unknown index="31"/>
      <Unknown index="32"/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
