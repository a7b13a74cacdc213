<?xml version="1.0" encoding="UTF-8"?>
<!-- PdPlusDampingControllerC: the interface of the pythonfmu PdPlusDampingController (same names, units, starts
     and value references), implemented in C (pd_plus_damping_controller.c). -->
<fmiModelDescription fmiVersion="2.0" modelName="PdPlusDampingControllerC" guid="{8d3f6a21-47c9-4e5b-b0a2-6c19e7f4d358}"
  description="PD2: PD+damping teleoperation controller with gravity compensation (after Hua and Liu), in C" author="teleop-cosim"
  generationTool="teleop-cosim (hand-written C)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="PdPlusDampingControllerC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="1/s" />
    <Unit name="N.m" />
    <Unit name="N.m.s/rad" />
    <Unit name="N.m/rad" />
    <Unit name="m/s2" />
    <Unit name="rad" />
    <Unit name="rad/s" />
    <Unit name="rad/s2" />
    <Unit name="s" />
  </UnitDefinitions>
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
    <ScalarVariable name="W_norm" valueReference="19" description="Frobenius norm of W_hat (this law has none: constant 0)" causality="output" variability="constant" initial="exact">
      <Real start="0" />
    </ScalarVariable>
    <ScalarVariable name="omega_hat" valueReference="20" description="estimated uncertainty bound (this law has none: constant 0)" causality="output" variability="constant" initial="exact">
      <Real start="0" unit="N.m" />
    </ScalarVariable>
    <ScalarVariable name="sample_period" valueReference="21" description="time between two samples of the law, outputs held in between (0: every communication point)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="s" />
    </ScalarVariable>
    <ScalarVariable name="next_event_time" valueReference="22" description="next sample instant (inf: every communication point)" causality="output" variability="discrete" initial="calculated">
      <Real unit="s" />
    </ScalarVariable>
    <ScalarVariable name="K[1]" valueReference="23" description="position gain K, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="40" unit="N.m/rad" />
    </ScalarVariable>
    <ScalarVariable name="K[2]" valueReference="24" description="position gain K, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="40" unit="N.m/rad" />
    </ScalarVariable>
    <ScalarVariable name="D[1]" valueReference="25" description="gain D on the velocity error q' - qr', joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="4" unit="N.m.s/rad" />
    </ScalarVariable>
    <ScalarVariable name="D[2]" valueReference="26" description="gain D on the velocity error q' - qr', joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="4" unit="N.m.s/rad" />
    </ScalarVariable>
    <ScalarVariable name="B[1]" valueReference="27" description="damping gain B on q', joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="10" unit="N.m.s/rad" />
    </ScalarVariable>
    <ScalarVariable name="B[2]" valueReference="28" description="damping gain B on q', joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="10" unit="N.m.s/rad" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[1]" valueReference="29" description="nominal model z1" causality="parameter" variability="fixed" initial="exact">
      <Real start="2.5" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[2]" valueReference="30" description="nominal model z2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.7" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[3]" valueReference="31" description="nominal model z3" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[4]" valueReference="32" description="nominal model z4" causality="parameter" variability="fixed" initial="exact">
      <Real start="3" />
    </ScalarVariable>
    <ScalarVariable name="z_nom[5]" valueReference="33" description="nominal model z5" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8" />
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="34" description="gravity of the nominal model" causality="parameter" variability="fixed" initial="exact">
      <Real start="9.8" unit="m/s2" />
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
      <Unknown index="20" dependencies="" />
      <Unknown index="21" dependencies="" />
      <Unknown index="23" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13" />
    </Outputs>
    <InitialUnknowns>
      <Unknown index="14" />
      <Unknown index="15" />
      <Unknown index="16" />
      <Unknown index="17" />
      <Unknown index="18" />
      <Unknown index="19" />
      <Unknown index="23" />
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>