<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PamSensor" guid="{9dcd52a2-be30-7983-f44f-167a9a47132c}" description="Position sensor of the PAM rig: delayed, noisy, quantized contraction y_meas and a filtered-differentiator velocity v_est, as a rig without a velocity sensor gives them to the controller" version="0.1.0" generationTool="PAM co-simulation export layer 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="PamSensor" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Initialization, synthesis results and other events"/>
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that returned fmi2Discard"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error, with the reason"/>
    <Category name="logStatusFatal" description="Calls that returned fmi2Fatal, with the reason"/>
    <Category name="logAll" description="Every message"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.0001"/>
  <ModelVariables>
    <ScalarVariable name="y" valueReference="0" description="True contraction (PamPlant&apos;s y)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y_meas" valueReference="1" description="Measured contraction: y delayed by delay, plus white noise, rounded to a multiple of resolution" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="v_est" valueReference="2" description="Estimated velocity: y_meas through s / (1 + s / (2 pi cutoff))^order, discretised by Tustin&apos;s rule" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="resolution" valueReference="3" description="Quantization step of the reading (0 = none; an encoder&apos;s count)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="0.000001"/>
    </ScalarVariable>
    <ScalarVariable name="noise_sd" valueReference="4" description="Standard deviation of the white noise added before quantization (0 = none)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="seed" valueReference="5" description="Seed of the noise generator (ChaCha8): equal seeds give equal noise, other seeds other noise" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="delay" valueReference="6" description="Transport delay of the reading (exact in whole communication steps)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="cutoff" valueReference="7" description="Cutoff frequency of the velocity filter (positive)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0" start="50"/>
    </ScalarVariable>
    <ScalarVariable name="order" valueReference="8" description="Order of the velocity filter&apos;s low-pass (1 to 4)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="1" max="4" start="2"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="2" dependencies="1" dependenciesKind="dependent"/>
      <Unknown index="3" dependencies="1" dependenciesKind="dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="2"/>
      <Unknown index="3"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
