<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="PamReference" instantiationToken="{0c0a39c5-d45e-0d51-9b1e-54b977c12c64}" description="Reference trajectory of the PAM: y_ref = offset - amplitude cos(2 pi freq t), with v_ref and a_ref" version="0.1.0" generationTool="PAM co-simulation export layer 0.1.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="PamReference" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="PamReference" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialization, synthesis results and other events"/>
    <Category name="logStatusWarning" description="Calls that returned fmi3Warning"/>
    <Category name="logStatusDiscard" description="Calls that returned fmi3Discard"/>
    <Category name="logStatusError" description="Calls that returned fmi3Error, with the reason"/>
    <Category name="logStatusFatal" description="Calls that returned fmi3Fatal, with the reason"/>
    <Category name="logAll" description="Every message"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.0001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="6" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="y_ref" valueReference="0" description="Reference contraction" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="v_ref" valueReference="1" description="Reference velocity" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="a_ref" valueReference="2" description="Reference acceleration" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="offset" valueReference="3" description="Mean contraction" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0125"/>
    <Float64 name="amplitude" valueReference="4" description="Half the stroke" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" start="0.0125"/>
    <Float64 name="freq" valueReference="5" description="Frequency" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0" start="0.25"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="0" dependencies="" dependenciesKind=""/>
    <Output valueReference="1" dependencies="" dependenciesKind=""/>
    <Output valueReference="2" dependencies="" dependenciesKind=""/>
    <InitialUnknown valueReference="0"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
