<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="PamPlant" guid="{c4555786-2bf3-6616-3100-f4327927a3e5}" description="Three-element pneumatic artificial muscle lifting a load: M y&apos;&apos; + B y&apos; + K y = F0 + F1 p - M g + F_ext, with the spring switch at p0, the inflation/deflation damping switch, optional pressure lag and saturation" version="0.1.0" generationTool="PAM co-simulation export layer 0.1.0" variableNamingConvention="flat" numberOfEventIndicators="3">
  <ModelExchange modelIdentifier="PamPlant" needsExecutionTool="false" completedIntegratorStepNotNeeded="true" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <CoSimulation modelIdentifier="PamPlant" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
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
    <Category name="logStatusWarning" description="Calls that returned fmi2Warning"/>
    <Category name="logStatusDiscard" description="Calls that returned fmi2Discard"/>
    <Category name="logStatusError" description="Calls that returned fmi2Error, with the reason"/>
    <Category name="logStatusFatal" description="Calls that returned fmi2Fatal, with the reason"/>
    <Category name="logAll" description="Every message"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="20" stepSize="0.0001"/>
  <ModelVariables>
    <ScalarVariable name="p_cmd" valueReference="0" description="Commanded chamber pressure (gauge), held over each step" causality="input" variability="continuous">
      <Real unit="Pa" start="30304.285714285714"/>
    </ScalarVariable>
    <ScalarVariable name="F_ext" valueReference="1" description="External force on the load, positive along y" causality="input" variability="continuous">
      <Real unit="N" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y" valueReference="2" description="Contraction of the muscle (positive when it shortens); a continuous state" causality="output" variability="continuous" initial="calculated">
      <Real unit="m" nominal="0.01"/>
    </ScalarVariable>
    <ScalarVariable name="v" valueReference="3" description="Contraction velocity dy/dt; a continuous state" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s" derivative="3" nominal="0.1"/>
    </ScalarVariable>
    <ScalarVariable name="p" valueReference="4" description="Chamber pressure (gauge)" causality="output" variability="continuous" initial="calculated">
      <Real unit="Pa"/>
    </ScalarVariable>
    <ScalarVariable name="subsystem" valueReference="5" description="Active subsystem of the switch model (eq 12): 1 p &gt; p0 (K10, K11) inflating (B10, B11), 2 p &lt;= p0 (K20, K21) inflating, 3 p &gt; p0 deflating (B20, B21), 4 p &lt;= p0 deflating" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <ScalarVariable name="F" valueReference="6" description="Muscle force F0 + F1 p (eq 5)" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F0" valueReference="7" description="Force at zero pressure (eq 5, Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N" start="-202.32"/>
    </ScalarVariable>
    <ScalarVariable name="F1" valueReference="8" description="Force per pressure (eq 5, Table I)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/Pa" min="0" start="0.007"/>
    </ScalarVariable>
    <ScalarVariable name="K10" valueReference="9" description="Spring coefficient offset for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="17845"/>
    </ScalarVariable>
    <ScalarVariable name="K11" valueReference="10" description="Spring coefficient slope for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/(m.Pa)" start="0.011"/>
    </ScalarVariable>
    <ScalarVariable name="K20" valueReference="11" description="Spring coefficient offset for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/m" start="77548"/>
    </ScalarVariable>
    <ScalarVariable name="K21" valueReference="12" description="Spring coefficient slope for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N/(m.Pa)" start="-0.206"/>
    </ScalarVariable>
    <ScalarVariable name="B10" valueReference="13" description="Damping offset while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="1546"/>
    </ScalarVariable>
    <ScalarVariable name="B11" valueReference="14" description="Damping slope while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/(m.Pa)" start="0.067"/>
    </ScalarVariable>
    <ScalarVariable name="B20" valueReference="15" description="Damping offset while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/m" start="15424"/>
    </ScalarVariable>
    <ScalarVariable name="B21" valueReference="16" description="Damping slope while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="N.s/(m.Pa)" start="0.004"/>
    </ScalarVariable>
    <ScalarVariable name="p0" valueReference="17" description="Critical pressure of the spring switch (gauge)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" min="0" start="325420"/>
    </ScalarVariable>
    <ScalarVariable name="m0" valueReference="18" description="Fixture mass moved with the load (M = m0 + load)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0" start="1"/>
    </ScalarVariable>
    <ScalarVariable name="load" valueReference="19" description="Load mass" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="20" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" start="9.81"/>
    </ScalarVariable>
    <ScalarVariable name="tau_p" valueReference="21" description="Time constant of the pressure lag (0 = none)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="p_min" valueReference="22" description="Lowest chamber pressure (saturation, on by default)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" min="0" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="p_max" valueReference="23" description="Highest chamber pressure (saturation, on by default)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Pa" min="0" start="700000"/>
    </ScalarVariable>
    <ScalarVariable name="damping_rule" valueReference="24" description="Damping branch rule: 0 sign of velocity, 1 sign of dp/dt" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="1" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="y_start" valueReference="25" description="Initial contraction (at rest, with its holding pressure)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="v_start" valueReference="26" description="Initial contraction velocity" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="p_lag" valueReference="27" description="Chamber pressure as the state of the pressure lag (Model Exchange); constant when tau_p = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="Pa" nominal="100000"/>
    </ScalarVariable>
    <ScalarVariable name="a" valueReference="28" description="Contraction acceleration dv/dt (eqs 1-7)" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s2" derivative="4"/>
    </ScalarVariable>
    <ScalarVariable name="p_lag_rate" valueReference="29" description="dp_lag/dt = (sat(p_cmd) - p_lag) / tau_p, 0 when tau_p = 0" causality="local" variability="continuous" initial="calculated">
      <Real unit="Pa/s" derivative="28"/>
    </ScalarVariable>
    <ScalarVariable name="z_reversal" valueReference="30" description="Event indicator of the damping switch under damping_rule = 0: the velocity (1 otherwise)" causality="local" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <ScalarVariable name="z_spring" valueReference="31" description="Event indicator of the spring switch: p - p0" causality="local" variability="continuous" initial="calculated">
      <Real unit="Pa"/>
    </ScalarVariable>
    <ScalarVariable name="z_inflation" valueReference="32" description="Event indicator of the damping switch under damping_rule = 1: sat(p_cmd) - p_lag (1 otherwise)" causality="local" variability="continuous" initial="calculated">
      <Real unit="Pa"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="3" dependencies="3" dependenciesKind="dependent"/>
      <Unknown index="4" dependencies="4" dependenciesKind="dependent"/>
      <Unknown index="5" dependencies="1 28" dependenciesKind="dependent dependent"/>
      <Unknown index="6" dependencies="" dependenciesKind=""/>
      <Unknown index="7" dependencies="1 28" dependenciesKind="dependent dependent"/>
    </Outputs>
    <Derivatives>
      <Unknown index="4" dependencies="4" dependenciesKind="dependent"/>
      <Unknown index="29" dependencies="1 2 3 4 28" dependenciesKind="dependent dependent dependent dependent dependent"/>
      <Unknown index="30" dependencies="1 28" dependenciesKind="dependent dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="28"/>
      <Unknown index="29"/>
      <Unknown index="30"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
