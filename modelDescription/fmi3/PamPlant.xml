<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="PamPlant" instantiationToken="{c4555786-2bf3-6616-3100-f4327927a3e5}" description="Three-element pneumatic artificial muscle lifting a load: M y&apos;&apos; + B y&apos; + K y = F0 + F1 p - M g + F_ext, with the spring switch at p0, the inflation/deflation damping switch, optional pressure lag and saturation" version="0.1.0" generationTool="PAM co-simulation export layer 0.1.0" variableNamingConvention="flat">
  <ModelExchange modelIdentifier="PamPlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" needsCompletedIntegratorStep="false" providesEvaluateDiscreteStates="false"/>
  <CoSimulation modelIdentifier="PamPlant" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>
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
    <Unit name="Pa/s"><BaseUnit kg="1" m="-1" s="-3"/></Unit>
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
    <Float64 name="time" valueReference="33" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="p_cmd" valueReference="0" description="Commanded chamber pressure (gauge), held over each step" causality="input" variability="continuous" unit="Pa" start="30304.285714285714"/>
    <Float64 name="F_ext" valueReference="1" description="External force on the load, positive along y" causality="input" variability="continuous" unit="N" start="0"/>
    <Float64 name="y" valueReference="2" description="Contraction of the muscle (positive when it shortens); a continuous state" causality="output" variability="continuous" initial="calculated" unit="m" nominal="0.01"/>
    <Float64 name="v" valueReference="3" description="Contraction velocity dy/dt; a continuous state" causality="output" variability="continuous" initial="calculated" unit="m/s" derivative="2" nominal="0.1"/>
    <Float64 name="p" valueReference="4" description="Chamber pressure (gauge)" causality="output" variability="continuous" initial="calculated" unit="Pa"/>
    <Int32 name="subsystem" valueReference="5" description="Active subsystem of the switch model (eq 12): 1 p &gt; p0 (K10, K11) inflating (B10, B11), 2 p &lt;= p0 (K20, K21) inflating, 3 p &gt; p0 deflating (B20, B21), 4 p &lt;= p0 deflating" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="F" valueReference="6" description="Muscle force F0 + F1 p (eq 5)" causality="output" variability="continuous" initial="calculated" unit="N"/>
    <Float64 name="F0" valueReference="7" description="Force at zero pressure (eq 5, Table I)" causality="parameter" variability="fixed" initial="exact" unit="N" start="-202.32"/>
    <Float64 name="F1" valueReference="8" description="Force per pressure (eq 5, Table I)" causality="parameter" variability="fixed" initial="exact" unit="N/Pa" min="0" start="0.007"/>
    <Float64 name="K10" valueReference="9" description="Spring coefficient offset for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact" unit="N/m" start="17845"/>
    <Float64 name="K11" valueReference="10" description="Spring coefficient slope for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact" unit="N/(m.Pa)" start="0.011"/>
    <Float64 name="K20" valueReference="11" description="Spring coefficient offset for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact" unit="N/m" start="77548"/>
    <Float64 name="K21" valueReference="12" description="Spring coefficient slope for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact" unit="N/(m.Pa)" start="-0.206"/>
    <Float64 name="B10" valueReference="13" description="Damping offset while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" start="1546"/>
    <Float64 name="B11" valueReference="14" description="Damping slope while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact" unit="N.s/(m.Pa)" start="0.067"/>
    <Float64 name="B20" valueReference="15" description="Damping offset while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" start="15424"/>
    <Float64 name="B21" valueReference="16" description="Damping slope while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact" unit="N.s/(m.Pa)" start="0.004"/>
    <Float64 name="p0" valueReference="17" description="Critical pressure of the spring switch (gauge)" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" start="325420"/>
    <Float64 name="m0" valueReference="18" description="Fixture mass moved with the load (M = m0 + load)" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" start="1"/>
    <Float64 name="load" valueReference="19" description="Load mass" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" start="0"/>
    <Float64 name="g" valueReference="20" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact" unit="m/s2" start="9.81"/>
    <Float64 name="tau_p" valueReference="21" description="Time constant of the pressure lag (0 = none)" causality="parameter" variability="fixed" initial="exact" unit="s" min="0" start="0"/>
    <Float64 name="p_min" valueReference="22" description="Lowest chamber pressure (saturation, on by default)" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" start="0"/>
    <Float64 name="p_max" valueReference="23" description="Highest chamber pressure (saturation, on by default)" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" start="700000"/>
    <Int32 name="damping_rule" valueReference="24" description="Damping branch rule: 0 sign of velocity, 1 sign of dp/dt" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Float64 name="y_start" valueReference="25" description="Initial contraction (at rest, with its holding pressure)" causality="parameter" variability="fixed" initial="exact" unit="m" start="0"/>
    <Float64 name="v_start" valueReference="26" description="Initial contraction velocity" causality="parameter" variability="fixed" initial="exact" unit="m/s" start="0"/>
    <Float64 name="p_lag" valueReference="27" description="Chamber pressure as the state of the pressure lag (Model Exchange); constant when tau_p = 0" causality="local" variability="continuous" initial="calculated" unit="Pa" nominal="100000"/>
    <Float64 name="a" valueReference="28" description="Contraction acceleration dv/dt (eqs 1-7)" causality="local" variability="continuous" initial="calculated" unit="m/s2" derivative="3"/>
    <Float64 name="p_lag_rate" valueReference="29" description="dp_lag/dt = (sat(p_cmd) - p_lag) / tau_p, 0 when tau_p = 0" causality="local" variability="continuous" initial="calculated" unit="Pa/s" derivative="27"/>
    <Float64 name="z_reversal" valueReference="30" description="Event indicator of the damping switch under damping_rule = 0: the velocity (1 otherwise)" causality="local" variability="continuous" initial="calculated" unit="m/s"/>
    <Float64 name="z_spring" valueReference="31" description="Event indicator of the spring switch: p - p0" causality="local" variability="continuous" initial="calculated" unit="Pa"/>
    <Float64 name="z_inflation" valueReference="32" description="Event indicator of the damping switch under damping_rule = 1: sat(p_cmd) - p_lag (1 otherwise)" causality="local" variability="continuous" initial="calculated" unit="Pa"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="2" dependencies="2" dependenciesKind="dependent"/>
    <Output valueReference="3" dependencies="3" dependenciesKind="dependent"/>
    <Output valueReference="4" dependencies="0 27" dependenciesKind="dependent dependent"/>
    <Output valueReference="5" dependencies="" dependenciesKind=""/>
    <Output valueReference="6" dependencies="0 27" dependenciesKind="dependent dependent"/>
    <ContinuousStateDerivative valueReference="3" dependencies="3" dependenciesKind="dependent"/>
    <ContinuousStateDerivative valueReference="28" dependencies="0 1 2 3 27" dependenciesKind="dependent dependent dependent dependent dependent"/>
    <ContinuousStateDerivative valueReference="29" dependencies="0 27" dependenciesKind="dependent dependent"/>
    <InitialUnknown valueReference="2"/>
    <InitialUnknown valueReference="3"/>
    <InitialUnknown valueReference="4"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="27"/>
    <InitialUnknown valueReference="28"/>
    <InitialUnknown valueReference="29"/>
    <EventIndicator valueReference="30"/>
    <EventIndicator valueReference="31"/>
    <EventIndicator valueReference="32"/>
  </ModelStructure>
</fmiModelDescription>
