<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Ball" guid="{0b5c1d3e-ball-4e2f-8a1b-000000000002}"
  description="A bouncing ball with restitution e and a kick dv at t_kick" generationTool="pamsim tests"
  variableNamingConvention="flat" numberOfEventIndicators="1">
  <ModelExchange modelIdentifier="Ball"/>
  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="3" tolerance="1e-8"/>
  <ModelVariables>
    <ScalarVariable name="h" valueReference="0" causality="output" variability="continuous" initial="calculated" description="height">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="der(h)" valueReference="2" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="1"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="1" causality="output" variability="continuous" initial="calculated" description="velocity">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="der(v)" valueReference="3" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="3"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="4" causality="parameter" variability="fixed" description="gravity">
      <Real start="9.81" unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="e" valueReference="5" causality="parameter" variability="fixed" description="restitution">
      <Real start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="h0" valueReference="6" causality="parameter" variability="fixed" description="start height">
      <Real start="1" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="t_kick" valueReference="7" causality="parameter" variability="fixed" description="time of the kick">
      <Real start="1e300" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="dv" valueReference="8" causality="parameter" variability="fixed" description="velocity added by the kick">
      <Real start="0" unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="bounces" valueReference="9" causality="output" variability="discrete" initial="calculated" description="bounces so far">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="1"/>
      <Unknown index="3" dependencies="3"/>
      <Unknown index="10" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="4" dependencies=""/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="1" dependencies="7"/>
      <Unknown index="3" dependencies=""/>
      <Unknown index="10" dependencies=""/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
