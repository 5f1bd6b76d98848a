<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="PamSensor" instantiationToken="{9dcd52a2-be30-7983-f44f-167a9a47132c}" description="Position sensor of the PAM rig: delayed, noisy, quantized contraction y_meas and a filtered-differentiator velocity v_est, as a rig without a velocity sensor gives them to the controller" version="0.1.0" generationTool="PAM co-simulation export layer 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="PamSensor" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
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
    <Float64 name="time" valueReference="9" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="y" valueReference="0" description="True contraction (PamPlant&apos;s y)" causality="input" variability="continuous" unit="m" start="0"/>
    <Float64 name="y_meas" valueReference="1" description="Measured contraction: y delayed by delay, plus white noise, rounded to a multiple of resolution" causality="output" variability="continuous" initial="calculated" unit="m"/>
    <Float64 name="v_est" valueReference="2" description="Estimated velocity: y_meas through s / (1 + s / (2 pi cutoff))^order, discretised by Tustin&apos;s rule" causality="output" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="resolution" valueReference="3" description="Quantization step of the reading (0 = none; an encoder&apos;s count)" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" start="0.000001"/>
    <Float64 name="noise_sd" valueReference="4" description="Standard deviation of the white noise added before quantization (0 = none)" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" start="0"/>
    <Int32 name="seed" valueReference="5" description="Seed of the noise generator (ChaCha8): equal seeds give equal noise, other seeds other noise" causality="parameter" variability="fixed" initial="exact" min="0" start="1"/>
    <Float64 name="delay" valueReference="6" description="Transport delay of the reading (exact in whole communication steps)" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" start="0"/>
    <Float64 name="cutoff" valueReference="7" description="Cutoff frequency of the velocity filter (positive)" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0" start="50"/>
    <Int32 name="order" valueReference="8" description="Order of the velocity filter&apos;s low-pass (1 to 4)" causality="parameter" variability="fixed" initial="exact" min="1" max="4" start="2"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="1" dependencies="0" dependenciesKind="dependent"/>
    <Output valueReference="2" dependencies="0" dependenciesKind="dependent"/>
    <InitialUnknown valueReference="1"/>
    <InitialUnknown valueReference="2"/>
  </ModelStructure>
</fmiModelDescription>
