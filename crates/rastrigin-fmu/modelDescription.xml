<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="rastrigin" guid="{9c2d51e7-3f08-4b6a-a1d4-7e5b0c83f219}"
  description="A shifted, anisotropic Rastrigin function of x1..x4: global minimum f = 0 at (1.3, -2.1, 3.7, 31.4), about 14 000 local minima in the box"
  generationTool="hpis (crates/rastrigin-fmu)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="rastrigin" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <LogCategories>
    <Category name="logStatusError"/>
    <Category name="logStatusFatal"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="1"/>
  <ModelVariables>
    <ScalarVariable name="x1" valueReference="0" causality="parameter" variability="fixed" initial="exact" description="first coordinate (ripple period 1)">
      <Real min="-5.12" max="5.12" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x2" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="second coordinate (ripple period 0.5)">
      <Real min="-3" max="3" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x3" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="third coordinate (ripple period 2.5)">
      <Real min="-10" max="10" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="x4" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="fourth coordinate (ripple period 10)">
      <Real min="0" max="100" start="50"/>
    </ScalarVariable>
    <ScalarVariable name="f" valueReference="4" causality="output" variability="continuous" initial="calculated" description="the function's value at (x1, x2, x3, x4)">
      <Real min="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="5" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="5" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
