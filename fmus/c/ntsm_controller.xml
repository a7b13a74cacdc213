<?xml version="1.0" encoding="UTF-8"?>
<!-- NtsmControllerC: the interface of the pythonfmu NtsmController (same names, units, starts and value
     references), implemented in C (ntsm_controller.c). -->
<fmiModelDescription fmiVersion="2.0" modelName="NtsmControllerC" guid="{5c1e9b7a-3d42-4f08-9a6e-2b7d0c4e8f13}"
  description="Adaptive finite-time integral NTSM controller with RBF compensation (Zhang, Song, Shen), in C" author="teleop-cosim"
  generationTool="teleop-cosim (hand-written C)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="NtsmControllerC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="1/s" />
    <Unit name="1/s2" />
    <Unit name="N.m" />
    <Unit name="N.m.s/rad" />
    <Unit name="m/s2" />
    <Unit name="rad" />
    <Unit name="rad/s" />
    <Unit name="rad/s2" />
    <Unit name="s" />
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="ReceivedAcceleration" description="The remote acceleration a sliding-mode controller feeds forward (eq. (15)).">
      <Enumeration>
        <Item name="input" value="0" description="the ddqr input as received"/>
        <Item name="low_pass" value="1" description="ddqr through a first-order low-pass of time constant ddqr_filter"/>
        <Item name="from_velocity" value="2" description="the filtered derivative of the received velocity dqr"/>
        <Item name="zero" value="3" description="none"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="q[1]" valueReference="0" description="local joint position, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad" />
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="1" description="local joint position, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad" />
    </ScalarVariable>
    <ScalarVariable name="dq[1]" valueReference="2" description="local joint velocity, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad/s" />
    </ScalarVariable>
    <ScalarVariable name="dq[2]" valueReference="3" description="local joint velocity, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad/s" />
    </ScalarVariable>
    <ScalarVariable name="qr[1]" valueReference="4" description="remote joint position, delayed, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad" />
    </ScalarVariable>
    <ScalarVariable name="qr[2]" valueReference="5" description="remote joint position, delayed, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad" />
    </ScalarVariable>
    <ScalarVariable name="dqr[1]" valueReference="6" description="remote joint velocity, delayed, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad/s" />
    </ScalarVariable>
    <ScalarVariable name="dqr[2]" valueReference="7" description="remote joint velocity, delayed, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad/s" />
    </ScalarVariable>
    <ScalarVariable name="ddqr[1]" valueReference="8" description="remote joint acceleration, delayed, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad/s2" />
    </ScalarVariable>
    <ScalarVariable name="ddqr[2]" valueReference="9" description="remote joint acceleration, delayed, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad/s2" />
    </ScalarVariable>
    <ScalarVariable name="delay" valueReference="10" description="delay d of the remote signal" causality="input" variability="continuous">
      <Real start="0" unit="s" />
    </ScalarVariable>
    <ScalarVariable name="delay_rate" valueReference="11" description="d'" causality="input" variability="continuous">
      <Real start="0" />
    </ScalarVariable>
    <ScalarVariable name="delay_accel" valueReference="12" description="d''" causality="input" variability="continuous">
      <Real start="0" unit="1/s" />
    </ScalarVariable>
    <ScalarVariable name="tau[1]" valueReference="13" description="control torque, joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m" />
    </ScalarVariable>
    <ScalarVariable name="tau[2]" valueReference="14" description="control torque, joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m" />
    </ScalarVariable>
    <ScalarVariable name="e[1]" valueReference="15" description="synchronization error q - qr, joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" />
    </ScalarVariable>
    <ScalarVariable name="e[2]" valueReference="16" description="synchronization error q - qr, joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad" />
    </ScalarVariable>
    <ScalarVariable name="s[1]" valueReference="17" description="sliding variable, joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" />
    </ScalarVariable>
    <ScalarVariable name="s[2]" valueReference="18" description="sliding variable, joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s" />
    </ScalarVariable>
    <ScalarVariable name="W_norm" valueReference="19" description="Frobenius norm of W_hat" causality="output" variability="continuous" initial="calculated">
      <Real />
    </ScalarVariable>
    <ScalarVariable name="omega_hat" valueReference="20" description="estimated uncertainty bound" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m" />
    </ScalarVariable>
    <ScalarVariable name="sample_period" valueReference="21" description="time between two samples of the law, outputs held in between (0: every communication point)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="s" />
    </ScalarVariable>
    <ScalarVariable name="next_event_time" valueReference="22" description="next sample instant (inf: every communication point)" causality="output" variability="discrete" initial="calculated">
      <Real unit="s" />
    </ScalarVariable>
    <ScalarVariable name="K1[1]" valueReference="23" description="K1, eq. (16), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="11.8" unit="N.m.s/rad" />
    </ScalarVariable>
    <ScalarVariable name="K1[2]" valueReference="24" description="K1, eq. (16), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="11.2" unit="N.m.s/rad" />
    </ScalarVariable>
    <ScalarVariable name="K2[1]" valueReference="25" description="K2, eq. (16), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="8" />
    </ScalarVariable>
    <ScalarVariable name="K2[2]" valueReference="26" description="K2, eq. (16), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="7.8" />
    </ScalarVariable>
    <ScalarVariable name="sigma" valueReference="27" description="exponent sigma of eq. (16), 0 &lt; sigma &lt; 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.12" />
    </ScalarVariable>
    <ScalarVariable name="Gamma" valueReference="28" description="adaptation gain of W_hat, eq. (18)" causality="parameter" variability="fixed" initial="exact">
      <Real start="17.8" />
    </ScalarVariable>
    <ScalarVariable name="xi" valueReference="29" description="adaptation gain of omega_hat, eq. (20)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.1" />
    </ScalarVariable>
    <ScalarVariable name="mu" valueReference="30" description="dead zone of eq. (20)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.05" unit="rad/s" />
    </ScalarVariable>
    <ScalarVariable name="eta" valueReference="31" description="robust gain of eq. (17)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" unit="N.m" />
    </ScalarVariable>
    <ScalarVariable name="delta" valueReference="32" description="boundary layer of eq. (17): s / (||s|| + delta); 0 = paper" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="rad/s" />
    </ScalarVariable>
    <ScalarVariable name="s_eps" valueReference="33" description="||s|| + delta at or below which the switching term is off" causality="parameter" variability="fixed" initial="exact">
      <Real start="1e-09" unit="rad/s" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[1]" valueReference="34" description="nominal model z1" causality="parameter" variability="fixed" initial="exact">
      <Real start="2.5" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[2]" valueReference="35" description="nominal model z2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.7" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[3]" valueReference="36" description="nominal model z3" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[4]" valueReference="37" description="nominal model z4" causality="parameter" variability="fixed" initial="exact">
      <Real start="3" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[5]" valueReference="38" description="nominal model z5" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8" />
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="39" description="gravity of the nominal model" causality="parameter" variability="fixed" initial="exact">
      <Real start="9.8" unit="m/s2" />
    </ScalarVariable>
    <ScalarVariable name="rbf_nodes" valueReference="40" description="number of RBF nodes" causality="parameter" variability="fixed" initial="exact">
      <Integer start="7" />
    </ScalarVariable>
    <ScalarVariable name="rbf_c0" valueReference="41" description="centre of the first RBF node (every input dimension)" causality="parameter" variability="fixed" initial="exact">
      <Real start="-1.5" />
    </ScalarVariable>
    <ScalarVariable name="rbf_dc" valueReference="42" description="spacing of the RBF centres" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.5" />
    </ScalarVariable>
    <ScalarVariable name="rbf_b" valueReference="43" description="RBF width b" causality="parameter" variability="fixed" initial="exact">
      <Real start="10" />
    </ScalarVariable>
    <ScalarVariable name="ddqr_source" valueReference="44" description="The remote acceleration a sliding-mode controller feeds forward (eq. (15))." causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="ReceivedAcceleration" start="0"/>
    </ScalarVariable>
    <ScalarVariable name="ddqr_filter" valueReference="45" description="time constant of the low-pass or the differentiator of ddqr_source" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.01" unit="s" />
    </ScalarVariable>
    <ScalarVariable name="lam[1]" valueReference="46" description="lambda, eq. (12), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="6.6" unit="1/s" />
    </ScalarVariable>
    <ScalarVariable name="lam[2]" valueReference="47" description="lambda, eq. (12), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="6.1" unit="1/s" />
    </ScalarVariable>
    <ScalarVariable name="alpha[1]" valueReference="48" description="alpha, eq. (12), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="11.5" unit="1/s" />
    </ScalarVariable>
    <ScalarVariable name="alpha[2]" valueReference="49" description="alpha, eq. (12), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="11.8" unit="1/s" />
    </ScalarVariable>
    <ScalarVariable name="beta[1]" valueReference="50" description="beta, eq. (12), joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="5.15" unit="1/s2" />
    </ScalarVariable>
    <ScalarVariable name="beta[2]" valueReference="51" description="beta, eq. (12), joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="3.15" unit="1/s2" />
    </ScalarVariable>
    <ScalarVariable name="r1" valueReference="52" description="exponent r1, 1 &lt; r1 &lt; 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.2" />
    </ScalarVariable>
    <ScalarVariable name="r2" valueReference="53" description="exponent r2, 0 &lt; r2 &lt; 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.48" />
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="14" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
      <Unknown index="19" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
      <Unknown index="20" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
      <Unknown index="21" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
      <Unknown index="23" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
    </Outputs>
    <InitialUnknowns>
      <Unknown index="14" />
      <Unknown index="15" />
      <Unknown index="16" />
      <Unknown index="17" />
      <Unknown index="18" />
      <Unknown index="19" />
      <Unknown index="20" />
      <Unknown index="21" />
      <Unknown index="23" />
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>