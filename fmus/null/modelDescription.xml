<?xml version="1.0" encoding="UTF-8"?>
<!--
  The floor FMU of `cargo xtask bench`: ten Real outputs, no physics. Hand-written; its GUID
  is NullFmu::GUID in src/lib.rs (fmi2Instantiate refuses any other), so change both together.
-->
<fmiModelDescription
  fmiVersion="2.0"
  modelName="null"
  guid="{00000000-0000-4000-8000-6e756c6c0001}"
  description="Importer floor for benchmarks: fmi2DoStep does no work, ten constant Real outputs"
  version="0.1.0"
  generationTool="ieha-fmu xtask bench"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">

  <CoSimulation
    modelIdentifier="null"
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

  <LogCategories>
    <Category name="logStatusError"/>
    <Category name="logStatusWarning"/>
    <Category name="logStatusDiscard"/>
    <Category name="logStatusFatal"/>
    <Category name="logCalls"/>
    <Category name="logEvents"/>
  </LogCategories>

  <ModelVariables>
    <!-- 1 --> <ScalarVariable name="y0" valueReference="0" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 2 --> <ScalarVariable name="y1" valueReference="1" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 3 --> <ScalarVariable name="y2" valueReference="2" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 4 --> <ScalarVariable name="y3" valueReference="3" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 5 --> <ScalarVariable name="y4" valueReference="4" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 6 --> <ScalarVariable name="y5" valueReference="5" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 7 --> <ScalarVariable name="y6" valueReference="6" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 8 --> <ScalarVariable name="y7" valueReference="7" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 9 --> <ScalarVariable name="y8" valueReference="8" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <!-- 10 --> <ScalarVariable name="y9" valueReference="9" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
  </ModelVariables>

  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies=""/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="4" dependencies=""/>
      <Unknown index="5" dependencies=""/>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>

</fmiModelDescription>
