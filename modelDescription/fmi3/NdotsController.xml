<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="NdotsController" instantiationToken="{8aab4b9e-a652-95db-14c0-e5ebfb16d0c8}" description="Nonlinear disturbance observer based T-S fuzzy tracking controller of the PAM (NDOTS: eqs 18, 25-27) with gains from LMIs solved by Clarabel at the end of initialization" version="0.1.0" generationTool="PAM co-simulation export layer 0.1.0" variableNamingConvention="flat">
  <CoSimulation modelIdentifier="NdotsController" needsExecutionTool="false" canBeInstantiatedOnlyOncePerProcess="false" canGetAndSetFMUState="true" canSerializeFMUState="true" providesDirectionalDerivatives="false" providesAdjointDerivatives="false" providesPerElementDependencies="false" canHandleVariableCommunicationStepSize="true" maxOutputDerivativeOrder="0" providesIntermediateUpdate="false" mightReturnEarlyFromDoStep="false" canReturnEarlyAfterIntermediateUpdate="false" hasEventMode="true" providesEvaluateDiscreteStates="false"/>
  <UnitDefinitions>
    <Unit name="s"><BaseUnit s="1"/></Unit>
    <Unit name="Hz"><BaseUnit s="-1"/></Unit>
    <Unit name="1/s"><BaseUnit s="-1"/></Unit>
    <Unit name="1/s2"><BaseUnit s="-2"/></Unit>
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
    <Unit name="m2/kg"><BaseUnit kg="-1" m="2"/></Unit>
    <Unit name="1/m2"><BaseUnit m="-2"/></Unit>
    <Unit name="s/m2"><BaseUnit m="-2" s="1"/></Unit>
    <Unit name="s2/m2"><BaseUnit m="-2" s="2"/></Unit>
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
    <Float64 name="time" valueReference="84" description="Simulation time" causality="independent" variability="continuous" unit="s"/>
    <Float64 name="y_ref" valueReference="0" description="Reference contraction x_r" causality="input" variability="continuous" unit="m" start="0"/>
    <Float64 name="v_ref" valueReference="1" description="Reference velocity x_r&apos;" causality="input" variability="continuous" unit="m/s" start="0"/>
    <Float64 name="a_ref" valueReference="2" description="Reference acceleration x_r&apos;&apos; (used by the T-S laws, not by the PID)" causality="input" variability="continuous" unit="m/s2" start="0"/>
    <Float64 name="y" valueReference="3" description="Measured contraction x1" causality="input" variability="continuous" unit="m" start="0"/>
    <Float64 name="v" valueReference="4" description="Measured contraction velocity x2" causality="input" variability="continuous" unit="m/s" start="0"/>
    <Float64 name="p_cmd" valueReference="5" description="Pressure command u of eq 18, saturated to [p_min, p_max]" causality="output" variability="continuous" initial="calculated" unit="Pa"/>
    <Int32 name="subsystem" valueReference="6" description="Scheduled subsystem (eq 12, on what schedule selects), numbered as PamPlant&apos;s: 2 inflating, 4 deflating below p0 (the paper&apos;s trajectory), 1 and 3 above p0" causality="output" variability="discrete" initial="calculated"/>
    <Float64 name="w1" valueReference="7" description="Membership degree of the vertex f_min" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="w2" valueReference="8" description="Membership degree of the vertex (f_min + f_max)/2" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="w3" valueReference="9" description="Membership degree of the vertex f_max" causality="output" variability="continuous" initial="calculated"/>
    <Float64 name="F0" valueReference="10" description="Controller&apos;s model: force at zero pressure (eq 5)" causality="parameter" variability="fixed" initial="exact" unit="N" start="-202.32"/>
    <Float64 name="F1" valueReference="11" description="Controller&apos;s model: force per pressure (eq 5)" causality="parameter" variability="fixed" initial="exact" unit="N/Pa" min="0" start="0.007"/>
    <Float64 name="K10" valueReference="12" description="Controller&apos;s model: spring offset for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact" unit="N/m" start="17845"/>
    <Float64 name="K11" valueReference="13" description="Controller&apos;s model: spring slope for p &gt; p0 (eq 6)" causality="parameter" variability="fixed" initial="exact" unit="N/(m.Pa)" start="0.011"/>
    <Float64 name="K20" valueReference="14" description="Controller&apos;s model: spring offset for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact" unit="N/m" start="77548"/>
    <Float64 name="K21" valueReference="15" description="Controller&apos;s model: spring slope for p &lt;= p0 (eq 7)" causality="parameter" variability="fixed" initial="exact" unit="N/(m.Pa)" start="-0.206"/>
    <Float64 name="B10" valueReference="16" description="Controller&apos;s model: damping offset while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" start="1546"/>
    <Float64 name="B11" valueReference="17" description="Controller&apos;s model: damping slope while inflating (eq 3)" causality="parameter" variability="fixed" initial="exact" unit="N.s/(m.Pa)" start="0.067"/>
    <Float64 name="B20" valueReference="18" description="Controller&apos;s model: damping offset while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact" unit="N.s/m" start="15424"/>
    <Float64 name="B21" valueReference="19" description="Controller&apos;s model: damping slope while deflating (eq 4)" causality="parameter" variability="fixed" initial="exact" unit="N.s/(m.Pa)" start="0.004"/>
    <Float64 name="p0" valueReference="20" description="Controller&apos;s model: critical pressure of the spring switch" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" start="325420"/>
    <Float64 name="m0" valueReference="21" description="Controller&apos;s model: fixture mass (M = m0 + load)" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" start="1"/>
    <Float64 name="load" valueReference="22" description="Load mass the controller believes" causality="parameter" variability="fixed" initial="exact" unit="kg" min="0" start="0"/>
    <Float64 name="g" valueReference="23" description="Gravitational acceleration" causality="parameter" variability="fixed" initial="exact" unit="m/s2" start="9.81"/>
    <Float64 name="p_min" valueReference="24" description="Lowest pressure command" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" start="0"/>
    <Float64 name="p_max" valueReference="25" description="Highest pressure command" causality="parameter" variability="fixed" initial="exact" unit="Pa" min="0" start="700000"/>
    <Float64 name="alpha" valueReference="26" description="Decay rate imposed by the LMIs" causality="parameter" variability="fixed" initial="exact" unit="1/s" min="0" start="20"/>
    <Float64 name="sigma_frac" valueReference="27" description="Gaussian spread as a fraction of f_max - f_min" causality="parameter" variability="fixed" initial="exact" min="0" start="0.27"/>
    <Float64 name="range_margin" valueReference="28" description="Widening of each f range by this fraction of its width on each side" causality="parameter" variability="fixed" initial="exact" min="0" start="0.2"/>
    <Float64 name="ref_offset" valueReference="29" description="Expected reference: mean contraction" causality="parameter" variability="fixed" initial="exact" unit="m" start="0.0125"/>
    <Float64 name="ref_amplitude" valueReference="30" description="Expected reference: half the stroke" causality="parameter" variability="fixed" initial="exact" unit="m" min="0" start="0.0125"/>
    <Float64 name="ref_freq" valueReference="31" description="Expected reference: frequency" causality="parameter" variability="fixed" initial="exact" unit="Hz" min="0" start="0.25"/>
    <Float64 name="f_min1" valueReference="32" description="Override of f_min for subsystem 1 (0 = along the reference)" causality="parameter" variability="fixed" initial="exact" unit="m2/kg" min="0" start="0"/>
    <Float64 name="f_min2" valueReference="33" description="Override of f_min for subsystem 2 (0 = along the reference)" causality="parameter" variability="fixed" initial="exact" unit="m2/kg" min="0" start="0"/>
    <Float64 name="f_min3" valueReference="34" description="Override of f_min for subsystem 3 (0 = along the reference)" causality="parameter" variability="fixed" initial="exact" unit="m2/kg" min="0" start="0"/>
    <Float64 name="f_min4" valueReference="35" description="Override of f_min for subsystem 4 (0 = along the reference)" causality="parameter" variability="fixed" initial="exact" unit="m2/kg" min="0" start="0"/>
    <Float64 name="f_max1" valueReference="36" description="Override of f_max for subsystem 1 (0 = along the reference)" causality="parameter" variability="fixed" initial="exact" unit="m2/kg" min="0" start="0"/>
    <Float64 name="f_max2" valueReference="37" description="Override of f_max for subsystem 2 (0 = along the reference)" causality="parameter" variability="fixed" initial="exact" unit="m2/kg" min="0" start="0"/>
    <Float64 name="f_max3" valueReference="38" description="Override of f_max for subsystem 3 (0 = along the reference)" causality="parameter" variability="fixed" initial="exact" unit="m2/kg" min="0" start="0"/>
    <Float64 name="f_max4" valueReference="39" description="Override of f_max for subsystem 4 (0 = along the reference)" causality="parameter" variability="fixed" initial="exact" unit="m2/kg" min="0" start="0"/>
    <Float64 name="H1_1" valueReference="40" description="Gain of subsystem 1 on the position error" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Pa/m"/>
    <Float64 name="H1_2" valueReference="41" description="Gain of subsystem 1 on the velocity error" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Pa.s/m"/>
    <Float64 name="H2_1" valueReference="42" description="Gain of subsystem 2 on the position error" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Pa/m"/>
    <Float64 name="H2_2" valueReference="43" description="Gain of subsystem 2 on the velocity error" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Pa.s/m"/>
    <Float64 name="H3_1" valueReference="44" description="Gain of subsystem 3 on the position error" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Pa/m"/>
    <Float64 name="H3_2" valueReference="45" description="Gain of subsystem 3 on the velocity error" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Pa.s/m"/>
    <Float64 name="H4_1" valueReference="46" description="Gain of subsystem 4 on the position error" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Pa/m"/>
    <Float64 name="H4_2" valueReference="47" description="Gain of subsystem 4 on the velocity error" causality="calculatedParameter" variability="fixed" initial="calculated" unit="Pa.s/m"/>
    <Float64 name="decay1" valueReference="48" description="Certified decay rate of subsystem 1 (slowest vertex)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/s"/>
    <Float64 name="decay2" valueReference="49" description="Certified decay rate of subsystem 2 (slowest vertex)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/s"/>
    <Float64 name="decay3" valueReference="50" description="Certified decay rate of subsystem 3 (slowest vertex)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/s"/>
    <Float64 name="decay4" valueReference="51" description="Certified decay rate of subsystem 4 (slowest vertex)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/s"/>
    <Float64 name="f_lo1" valueReference="52" description="f_min in use for subsystem 1" causality="calculatedParameter" variability="fixed" initial="calculated" unit="m2/kg"/>
    <Float64 name="f_lo2" valueReference="53" description="f_min in use for subsystem 2" causality="calculatedParameter" variability="fixed" initial="calculated" unit="m2/kg"/>
    <Float64 name="f_lo3" valueReference="54" description="f_min in use for subsystem 3" causality="calculatedParameter" variability="fixed" initial="calculated" unit="m2/kg"/>
    <Float64 name="f_lo4" valueReference="55" description="f_min in use for subsystem 4" causality="calculatedParameter" variability="fixed" initial="calculated" unit="m2/kg"/>
    <Float64 name="f_hi1" valueReference="56" description="f_max in use for subsystem 1" causality="calculatedParameter" variability="fixed" initial="calculated" unit="m2/kg"/>
    <Float64 name="f_hi2" valueReference="57" description="f_max in use for subsystem 2" causality="calculatedParameter" variability="fixed" initial="calculated" unit="m2/kg"/>
    <Float64 name="f_hi3" valueReference="58" description="f_max in use for subsystem 3" causality="calculatedParameter" variability="fixed" initial="calculated" unit="m2/kg"/>
    <Float64 name="f_hi4" valueReference="59" description="f_max in use for subsystem 4" causality="calculatedParameter" variability="fixed" initial="calculated" unit="m2/kg"/>
    <Float64 name="P1_11" valueReference="60" description="Lyapunov matrix P = Q^-1 of subsystem 1, entry 11 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/m2"/>
    <Float64 name="P1_12" valueReference="61" description="Lyapunov matrix P = Q^-1 of subsystem 1, entry 12 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="s/m2"/>
    <Float64 name="P1_22" valueReference="62" description="Lyapunov matrix P = Q^-1 of subsystem 1, entry 22 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="s2/m2"/>
    <Float64 name="P2_11" valueReference="63" description="Lyapunov matrix P of subsystem 2, entry 11 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/m2"/>
    <Float64 name="P2_12" valueReference="64" description="Lyapunov matrix P of subsystem 2, entry 12 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="s/m2"/>
    <Float64 name="P2_22" valueReference="65" description="Lyapunov matrix P of subsystem 2, entry 22 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="s2/m2"/>
    <Float64 name="P3_11" valueReference="66" description="Lyapunov matrix P of subsystem 3, entry 11 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/m2"/>
    <Float64 name="P3_12" valueReference="67" description="Lyapunov matrix P of subsystem 3, entry 12 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="s/m2"/>
    <Float64 name="P3_22" valueReference="68" description="Lyapunov matrix P of subsystem 3, entry 22 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="s2/m2"/>
    <Float64 name="P4_11" valueReference="69" description="Lyapunov matrix P of subsystem 4, entry 11 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="1/m2"/>
    <Float64 name="P4_12" valueReference="70" description="Lyapunov matrix P of subsystem 4, entry 12 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="s/m2"/>
    <Float64 name="P4_22" valueReference="71" description="Lyapunov matrix P of subsystem 4, entry 22 (V = E&apos; P E, E = (e, e&apos;) in m, m/s)" causality="calculatedParameter" variability="fixed" initial="calculated" unit="s2/m2"/>
    <Int32 name="gain_source" valueReference="72" description="Where the gains come from: 0 the LMI synthesis that lmi_problem selects, 1 the paper&apos;s Tables II and III as printed, entering u = ... + H E as H = -H_printed (docs/paper-reading.md, Controllers)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Int32 name="lmi_problem" valueReference="73" description="LMI problem of the synthesis: 0 decay rate alpha with minimum effort, 1 Theorem 1 as printed (feasibility of (28)-(30), no decay rate, no objective)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
    <Int32 name="schedule" valueReference="74" description="What the subsystem switch is scheduled on: 0 the reference (inflation while v_ref &gt;= 0, spring branch from the holding pressure at y_ref), 1 the measured state (the sign of v, the holding pressure at y), 2 the damping branch from the reference and the spring branch from the measured pressure p" causality="parameter" variability="fixed" initial="exact" min="0" max="2" start="0"/>
    <Float64 name="p" valueReference="75" description="Measured chamber pressure (gauge), used only with schedule = 2, one communication step late: the law at a communication point schedules on the p of the point before (in initialization on the p set there), as a rig&apos;s sampled sensor gives it, so no output depends on p at the same instant and a loop through the plant&apos;s pressure is no algebraic loop; the start value is the nominal model&apos;s holding pressure at y = 0, below p0, so an unconnected p schedules as the reference does" causality="input" variability="continuous" unit="Pa" start="30304.285714285714"/>
    <Float64 name="paper_P1_eig" valueReference="76" description="Largest eigenvalue over the vertices of (A - B H)&apos; P + P (A - B H) (eq 40) for the paper&apos;s printed P1 and H1 on this model&apos;s subsystem 1, P in units of (0.01 m)^2: negative where the printed design is feasible" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="paper_P2_eig" valueReference="77" description="As paper_P1_eig for the printed P2, H2 on subsystem 2" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="paper_P3_eig" valueReference="78" description="As paper_P1_eig for the printed P3, H3 on subsystem 3" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="paper_P4_eig" valueReference="79" description="As paper_P1_eig for the printed P4, H4 on subsystem 4" causality="calculatedParameter" variability="fixed" initial="calculated"/>
    <Float64 name="d_hat" valueReference="80" description="Disturbance estimate d_hat = z + c1 y + c2 v (eq 25)" causality="output" variability="continuous" initial="calculated" unit="m/s2"/>
    <Float64 name="c1" valueReference="81" description="Observer gain on the position (eq 27; cancels in the estimate)" causality="parameter" variability="fixed" initial="exact" unit="1/s2" start="-5000"/>
    <Float64 name="c2" valueReference="82" description="Observer gain on the velocity per second (eq 30: c2 &gt; 0), the rate of d_tilde&apos; = -c2 d_tilde. The paper prints 0.003: read per 1e-4 s sample (this default) that is 30 1/s, read per second 0.003 1/s (a 333 s time constant: NDOTS would equal TS). The forward-Euler observer needs c2 h &lt; 2: initialization refuses a larger c2 at the default step 1e-4 s, and a step refuses it at its own h" causality="parameter" variability="fixed" initial="exact" unit="1/s" min="0" start="30"/>
    <Int32 name="inversion" valueReference="83" description="Input gain the law inverts: 0 the paper&apos;s fuzzy blend, 1 the exact f(y, v)" causality="parameter" variability="fixed" initial="exact" min="0" max="1" start="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies="0 1 2 3 4" dependenciesKind="dependent dependent dependent dependent dependent"/>
    <Output valueReference="6" dependencies="0 1 3 4" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="7" dependencies="0 1 3 4" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="8" dependencies="0 1 3 4" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="9" dependencies="0 1 3 4" dependenciesKind="dependent dependent dependent dependent"/>
    <Output valueReference="80" dependencies="3 4" dependenciesKind="dependent dependent"/>
    <InitialUnknown valueReference="5"/>
    <InitialUnknown valueReference="6"/>
    <InitialUnknown valueReference="7"/>
    <InitialUnknown valueReference="8"/>
    <InitialUnknown valueReference="9"/>
    <InitialUnknown valueReference="40"/>
    <InitialUnknown valueReference="41"/>
    <InitialUnknown valueReference="42"/>
    <InitialUnknown valueReference="43"/>
    <InitialUnknown valueReference="44"/>
    <InitialUnknown valueReference="45"/>
    <InitialUnknown valueReference="46"/>
    <InitialUnknown valueReference="47"/>
    <InitialUnknown valueReference="48"/>
    <InitialUnknown valueReference="49"/>
    <InitialUnknown valueReference="50"/>
    <InitialUnknown valueReference="51"/>
    <InitialUnknown valueReference="52"/>
    <InitialUnknown valueReference="53"/>
    <InitialUnknown valueReference="54"/>
    <InitialUnknown valueReference="55"/>
    <InitialUnknown valueReference="56"/>
    <InitialUnknown valueReference="57"/>
    <InitialUnknown valueReference="58"/>
    <InitialUnknown valueReference="59"/>
    <InitialUnknown valueReference="60"/>
    <InitialUnknown valueReference="61"/>
    <InitialUnknown valueReference="62"/>
    <InitialUnknown valueReference="63"/>
    <InitialUnknown valueReference="64"/>
    <InitialUnknown valueReference="65"/>
    <InitialUnknown valueReference="66"/>
    <InitialUnknown valueReference="67"/>
    <InitialUnknown valueReference="68"/>
    <InitialUnknown valueReference="69"/>
    <InitialUnknown valueReference="70"/>
    <InitialUnknown valueReference="71"/>
    <InitialUnknown valueReference="76"/>
    <InitialUnknown valueReference="77"/>
    <InitialUnknown valueReference="78"/>
    <InitialUnknown valueReference="79"/>
    <InitialUnknown valueReference="80"/>
  </ModelStructure>
</fmiModelDescription>
