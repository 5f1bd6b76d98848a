<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PidController" guid="{2cd18d9d-5f99-679e-230d-d45c97bd8857}" description="PID tracking controller of the PAM with holding-pressure bias and anti-windup (the paper&apos;s baseline)" version="0.1.0" generationTool="PAM co-simulation export layer 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="PidController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="kg"><BaseUnit kg="1"/></Unit>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
    <Unit name="m/s2"><BaseUnit m="1" s="-2"/></Unit>
    <Unit name="N"><BaseUnit kg="1" m="1" s="-2"/></Unit>
    <Unit name="Pa"><BaseUnit kg="1" m="-1" s="-2"/></Unit>
    <Unit name="N/Pa"><BaseUnit m="2"/></Unit>
    <Unit name="N/m"><BaseUnit kg="1" s="-2"/></Unit>
    <Unit name="N.s/m"><BaseUnit kg="1" s="-1"/></Unit>
    <Unit name="N/(m.Pa)"><BaseUnit m="1"/></Unit>
    <Unit name="N.s/(m.Pa)"><BaseUnit m="1" s="1"/></Unit>
    <Unit name="Pa/m"><BaseUnit kg="1" m="-2" s="-2"/></Unit>
    <Unit name="Pa.s/m"><BaseUnit kg="1" m="-2" s="-1"/></Unit>
    <Unit name="Pa/(m.s)"><BaseUnit kg="1" m="-2" s="-3"/></Unit>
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
    <ScalarVariable name="y_ref" valueReference="0" description="Reference contraction x_r" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v_ref" valueReference="1" description="Reference velocity x_r&apos;" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="a_ref" valueReference="2" description="Reference acceleration x_r&apos;&apos; (used by the T-S laws, not by the PID)" causality="input" variability="continuous">
      <Real unit="m/s2" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="3" description="Measured contraction x1" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="4" description="Measured contraction velocity x2" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="p_cmd" valueReference="5" description="Pressure command, saturated to [p_min, p_max]" causality="output" variability="continuous" initial="calculated">
      <Real unit="Pa"/>
    </ScalarVariable>
    <ScalarVariable name="saturated" valueReference="6" description="The command is clipped (the integral is frozen over the next step)" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="F0" valueReference="7" description="Controller&apos;s model: force at zero pressure (eq 5)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="-202.32"/>
    </ScalarVariable>
    <ScalarVariable name="F1" valueReference="8" description="Controller&apos;s model: force per pressure (eq 5)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/Pa" min="0" start="0.007"/>
    </ScalarVariable>
    <ScalarVariable name="K10" valueReference="9" description="Controller&apos;s model: spring offset for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="17845"/>
    </ScalarVariable>
    <ScalarVariable name="K11" valueReference="10" description="Controller&apos;s model: spring slope for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/(m.Pa)" start="0.011"/>
    </ScalarVariable>
    <ScalarVariable name="K20" valueReference="11" description="Controller&apos;s model: spring offset for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="77548"/>
    </ScalarVariable>
    <ScalarVariable name="K21" valueReference="12" description="Controller&apos;s model: spring slope for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/(m.Pa)" start="-0.206"/>
    </ScalarVariable>
    <ScalarVariable name="B10" valueReference="13" description="Controller&apos;s model: damping offset while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="1546"/>
    </ScalarVariable>
    <ScalarVariable name="B11" valueReference="14" description="Controller&apos;s model: damping slope while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/(m.Pa)" start="0.067"/>
    </ScalarVariable>
    <ScalarVariable name="B20" valueReference="15" description="Controller&apos;s model: damping offset while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="15424"/>
    </ScalarVariable>
    <ScalarVariable name="B21" valueReference="16" description="Controller&apos;s model: damping slope while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/(m.Pa)" start="0.004"/>
    </ScalarVariable>
    <ScalarVariable name="p0" valueReference="17" description="Controller&apos;s model: critical pressure of the spring switch" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" min="0" start="325420"/>
    </ScalarVariable>
    <ScalarVariable name="m0" valueReference="18" description="Controller&apos;s model: fixture mass (M = m0 + load)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="load" valueReference="19" description="Load mass the controller believes" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="20" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="p_min" valueReference="21" description="Lowest pressure command" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="p_max" valueReference="22" description="Highest pressure command" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" min="0" start="700000"/>
    </ScalarVariable>
    <ScalarVariable name="Kp" valueReference="23" description="Proportional gain (paper: 1e7)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa/m" start="10000000"/>
    </ScalarVariable>
    <ScalarVariable name="Ki" valueReference="24" description="Integral gain (paper: 2.1e8)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa/(m.s)" start="210000000"/>
    </ScalarVariable>
    <ScalarVariable name="Kd" valueReference="25" description="Gain on the velocity error v_ref - v (paper: 1e3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa.s/m" start="1000"/>
    </ScalarVariable>
    <ScalarVariable name="bias" valueReference="26" description="Constant command; at its start value, the holding pressure at y = 0 of the told model and load (F0, F1, K20, K21, m0 + load, g; K10, K11 above p0) for a bumpless start" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" start="30304.285714285714"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="6" dependencies="1 2 4 5" dependenciesKind="dependent dependent dependent dependent"/>
      <Unknown index="7" dependencies="1 2 4 5" dependenciesKind="dependent dependent dependent dependent"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6"/>
      <Unknown index="7"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
