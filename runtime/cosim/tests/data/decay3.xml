<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Decay3" instantiationToken="{6f1b2c2e-decay-4d0c-9a7e-000000000003}"
  description="x' = -k x + u by forward Euler; y = 3 u" generationTool="pamsim tests"
  variableNamingConvention="flat">
  <CoSimulation modelIdentifier="Decay3" canHandleVariableCommunicationStepSize="true" hasEventMode="true"/>
  <UnitDefinitions>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="s"><BaseUnit s="1"/></Unit>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="0.01"/>
  <ModelVariables>
    <Float64 name="time" valueReference="100" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="x" valueReference="0" causality="output" variability="continuous" initial="exact" start="1" description="state"/>
    <Float64 name="k" valueReference="1" causality="parameter" variability="fixed" start="2" unit="1/s" description="decay rate"/>
    <Float64 name="x0" valueReference="2" causality="parameter" variability="fixed" start="1" description="initial state"/>
    <Float64 name="fail_at" valueReference="3" causality="parameter" variability="fixed" start="1e300" unit="s" description="fmi3DoStep fails from this time on"/>
    <Float64 name="u" valueReference="4" causality="input" variability="continuous" start="0" description="forcing"/>
    <Int32 name="n" valueReference="5" causality="output" variability="discrete" initial="exact" start="0" description="steps done"/>
    <Boolean name="low" valueReference="6" causality="output" variability="discrete" initial="exact" start="false" description="x below 0.5"/>
    <Float64 name="y" valueReference="7" causality="output" variability="continuous" initial="calculated" description="3 u"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0" dependencies=""/>
    <Output valueReference="5" dependencies=""/>
    <Output valueReference="6" dependencies=""/>
    <Output valueReference="7" dependencies="4"/>
    <InitialUnknown valueReference="7" dependencies="4"/>
  </ModelStructure>
</fmiModelDescription>
