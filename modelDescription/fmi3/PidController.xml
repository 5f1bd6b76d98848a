<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="PidController" instantiationToken="{2cd18d9d-5f99-679e-230d-d45c97bd8857}" description="PID tracking controller of the PAM with holding-pressure bias and anti-windup (the paper&apos;s baseline)" version="0.1.0" generationTool="PAM co-simulation export layer 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="PidController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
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
    <Category name="logStatusWarning" description="Calls that returned fmi3Warning"/>
    <Category name="logStatusDiscard" description="Calls that returned fmi3Discard"/>
    <Category name="logStatusError" description="Calls that returned fmi3Error, with the reason"/>
    <Category name="logStatusFatal" description="Calls that returned fmi3Fatal, with the reason"/>
    <Category name="logAll" description="Every message"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.0001"/>
  <ModelVariables>
    <Float64 name="time" valueReference="27" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="y_ref" valueReference="0" description="Reference contraction x_r" causality="input" variability="continuous" unit="m" start="0"/>
    <Float64 name="v_ref" valueReference="1" description="Reference velocity x_r&apos;" causality="input" variability="continuous" unit="m/s" start="0"/>
    <Float64 name="a_ref" valueReference="2" description="Reference acceleration x_r&apos;&apos; (used by the T-S laws, not by the PID)" causality="input" variability="continuous" unit="m/s2" start="0"/>
    <Float64 name="y" valueReference="3" description="Measured contraction x1" causality="input" variability="continuous" unit="m" start="0"/>
    <Float64 name="v" valueReference="4" description="Measured contraction velocity x2" causality="input" variability="continuous" unit="m/s" start="0"/>
    <Float64 name="p_cmd" valueReference="5" description="Pressure command, saturated to [p_min, p_max]" causality="output" variability="continuous" initial="calculated" unit="Pa"/>
    <Boolean name="saturated" valueReference="6" description="The command is clipped (the integral is frozen over the next step)" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="F0" valueReference="7" description="Controller&apos;s model: force at zero pressure (eq 5)" causality="parameter" variability="fixed" initial="exact" unit="N" start="-202.32"/>
    <Float64 name="F1" valueReference="8" description="Controller&apos;s model: force per pressure (eq 5)" causality="parameter" variability="fixed" initial="exact" unit="N/Pa" min="0" start="0.007"/>
    <Float64 name="K10" valueReference="9" description="Controller&apos;s model: spring offset for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact" unit="N/m" start="17845"/>
    <Float64 name="K11" valueReference="10" description="Controller&apos;s model: spring slope for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact" unit="N/(m.Pa)" start="0.011"/>
    <Float64 name="K20" valueReference="11" description="Controller&apos;s model: spring offset for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact" unit="N/m" start="77548"/>
    <Float64 name="K21" valueReference="12" description="Controller&apos;s model: spring slope for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact" unit="N/(m.Pa)" start="-0.206"/>
    <Float64 name="B10" valueReference="13" description="Controller&apos;s model: damping offset while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" start="1546"/>
    <Float64 name="B11" valueReference="14" description="Controller&apos;s model: damping slope while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact" unit="N.s/(m.Pa)" start="0.067"/>
    <Float64 name="B20" valueReference="15" description="Controller&apos;s model: damping offset while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" start="15424"/>
    <Float64 name="B21" valueReference="16" description="Controller&apos;s model: damping slope while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact" unit="N.s/(m.Pa)" start="0.004"/>
    <Float64 name="p0" valueReference="17" description="Controller&apos;s model: critical pressure of the spring switch" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" start="325420"/>
    <Float64 name="m0" valueReference="18" description="Controller&apos;s model: fixture mass (M = m0 + load)" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" start="1"/>
    <Float64 name="load" valueReference="19" description="Load mass the controller believes" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" start="0"/>
    <Float64 name="g" valueReference="20" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact" unit="m/s2" start="9.81"/>
    <Float64 name="p_min" valueReference="21" description="Lowest pressure command" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" start="0"/>
    <Float64 name="p_max" valueReference="22" description="Highest pressure command" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" start="700000"/>
    <Float64 name="Kp" valueReference="23" description="Proportional gain (paper: 1e7)" causality="parameter" variability="fixed" initial="exact" unit="Pa/m" start="10000000"/>
    <Float64 name="Ki" valueReference="24" description="Integral gain (paper: 2.1e8)" causality="parameter" variability="fixed" initial="exact" unit="Pa/(m.s)" start="210000000"/>
    <Float64 name="Kd" valueReference="25" description="Gain on the velocity error v_ref - v (paper: 1e3)" causality="parameter" variability="fixed" initial="exact" unit="Pa.s/m" start="1000"/>
    <Float64 name="bias" valueReference="26" description="Constant command; at its start value, the holding pressure at y = 0 of the told model and load (F0, F1, K20, K21, m0 + load, g; K10, K11 above p0) for a bumpless start" causality="parameter" variability="fixed" initial="exact" unit="Pa" start="30304.285714285714"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies="0 1 3 4" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="6" dependencies="0 1 3 4" dependenciesKind="dependent dependent dependent dependent"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>
