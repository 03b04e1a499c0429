<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="bump_road" guid="{6b0f3c2e-9a41-4d8e-b7a5-2f1c0d9e8a37}"
  description="A road with one raised-cosine bump: the heights under the front and rear wheels of a car at constant speed"
  generationTool="hpis (crates/bump-road)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="bump_road" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logStatusError"/>
    <Category name="logStatusFatal"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="5" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="height" valueReference="0" causality="parameter" variability="fixed" initial="exact" description="bump height">
      <Real unit="m" min="0" start="0.05"/>
    </ScalarVariable>
    <ScalarVariable name="length" valueReference="1" causality="parameter" variability="fixed" initial="exact" description="bump length along the track (greater than 0)">
      <Real unit="m" min="0" start="2"/>
    </ScalarVariable>
    <ScalarVariable name="position" valueReference="2" causality="parameter" variability="fixed" initial="exact" description="where the bump starts along the front wheel's track">
      <Real unit="m" start="20"/>
    </ScalarVariable>
    <ScalarVariable name="speed" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="forward speed (greater than 0)">
      <Real unit="m/s" min="0" start="10"/>
    </ScalarVariable>
    <ScalarVariable name="wheelbase" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="distance the rear wheel trails the front">
      <Real unit="m" min="0" start="3.6"/>
    </ScalarVariable>
    <ScalarVariable name="zr_front" valueReference="5" causality="output" variability="continuous" initial="calculated" description="road height under the front wheel">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="zr_rear" valueReference="6" causality="output" variability="continuous" initial="calculated" description="road height under the rear wheel">
      <Real unit="m"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6" dependencies=""/>
      <Unknown index="7" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
