<?xml version="1.0" encoding="UTF-8"?>
<!-- WaveControllerC: the interface of the pythonfmu WaveController (same names, units, starts and value
     references), implemented in C (wave_controller.c). -->
<fmiModelDescription fmiVersion="2.0" modelName="WaveControllerC" guid="{f808d31b-c011-459e-8415-909c918160f9}"
  description="Wave-variable teleoperation (Niemeyer and Slotine), with a varying-delay gain or a time-domain passivity controller, in C" author="teleop-cosim"
  generationTool="teleop-cosim (hand-written C)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="WaveControllerC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="1/s"/>
    <Unit name="J"/>
    <Unit name="N.m"/>
    <Unit name="N.m.s/rad"/>
    <Unit name="N.m/rad"/>
    <Unit name="m/s2"/>
    <Unit name="rad"/>
    <Unit name="rad/s"/>
    <Unit name="rad/s2"/>
    <Unit name="s"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="WaveSide" description="Which end of the channel a wave-variable controller is.">
      <Enumeration>
        <Item name="master" value="0" description="velocity in, effort out: the channel as an impedance to the master"/>
        <Item name="slave" value="1" description="effort in, velocity commanded to the slave's local controller"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="WaveTreatment" description="What a wave-variable controller does to the wave it receives (teleopmodels.wave).">
      <Enumeration>
        <Item name="none" value="0" description="the wave as received"/>
        <Item name="delay_gain" value="1" description="scaled by sqrt(1 - d') (Lozano, Chopra, Spong 2002)"/>
        <Item name="tdpa" value="2" description="limited by the time-domain passivity observer and controller"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="q[1]" valueReference="0" description="local joint position, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="1" description="local joint position, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="dq[1]" valueReference="2" description="local joint velocity, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="dq[2]" valueReference="3" description="local joint velocity, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="qr[1]" valueReference="4" description="remote joint position, delayed, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="qr[2]" valueReference="5" description="remote joint position, delayed, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="dqr[1]" valueReference="6" description="remote joint velocity, delayed, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="dqr[2]" valueReference="7" description="remote joint velocity, delayed, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="ddqr[1]" valueReference="8" description="remote joint acceleration, delayed, joint 1" causality="input" variability="continuous">
      <Real start="0" unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="ddqr[2]" valueReference="9" description="remote joint acceleration, delayed, joint 2" causality="input" variability="continuous">
      <Real start="0" unit="rad/s2"/>
    </ScalarVariable>
    <ScalarVariable name="delay" valueReference="10" description="delay d of the remote signal" causality="input" variability="continuous">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="delay_rate" valueReference="11" description="d'" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="delay_accel" valueReference="12" description="d''" causality="input" variability="continuous">
      <Real start="0" unit="1/s"/>
    </ScalarVariable>
    <ScalarVariable name="tau[1]" valueReference="13" description="control torque, joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="tau[2]" valueReference="14" description="control torque, joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="e[1]" valueReference="15" description="synchronization error q - qr, joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="e[2]" valueReference="16" description="synchronization error q - qr, joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="s[1]" valueReference="17" description="sliding variable, joint 1" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="s[2]" valueReference="18" description="sliding variable, joint 2" causality="output" variability="continuous" initial="calculated">
      <Real unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="W_norm" valueReference="19" description="Frobenius norm of W_hat (this law has none: constant 0)" causality="output" variability="constant" initial="exact">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="omega_hat" valueReference="20" description="estimated uncertainty bound (this law has none: constant 0)" causality="output" variability="constant" initial="exact">
      <Real start="0" unit="N.m"/>
    </ScalarVariable>
    <ScalarVariable name="sample_period" valueReference="21" description="time between two samples of the law, outputs held in between (0: every communication point)" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="next_event_time" valueReference="22" description="next sample instant (inf: every communication point)" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="side" valueReference="23" description="Which end of the channel a wave-variable controller is." causality="parameter" variability="fixed" initial="exact">
      <Enumeration start="0" declaredType="WaveSide"/>
    </ScalarVariable>
    <ScalarVariable name="treatment" valueReference="24" description="What a wave-variable controller does to the wave it receives (teleopmodels.wave)." causality="parameter" variability="fixed" initial="exact">
      <Enumeration start="0" declaredType="WaveTreatment"/>
    </ScalarVariable>
    <ScalarVariable name="b[1]" valueReference="25" description="wave impedance, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="25" unit="N.m.s/rad"/>
    </ScalarVariable>
    <ScalarVariable name="b[2]" valueReference="26" description="wave impedance, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="25" unit="N.m.s/rad"/>
    </ScalarVariable>
    <ScalarVariable name="Kp[1]" valueReference="27" description="slave side: local position gain on the commanded motion, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="300" unit="N.m/rad"/>
    </ScalarVariable>
    <ScalarVariable name="Kp[2]" valueReference="28" description="slave side: local position gain on the commanded motion, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="300" unit="N.m/rad"/>
    </ScalarVariable>
    <ScalarVariable name="Kv[1]" valueReference="29" description="slave side: local velocity gain on the commanded motion, joint 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="30" unit="N.m.s/rad"/>
    </ScalarVariable>
    <ScalarVariable name="Kv[2]" valueReference="30" description="slave side: local velocity gain on the commanded motion, joint 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="30" unit="N.m.s/rad"/>
    </ScalarVariable>
    <ScalarVariable name="z_nom[1]" valueReference="31" description="nominal model z1" causality="parameter" variability="fixed" initial="exact">
      <Real start="2.5"/>
    </ScalarVariable>
    <ScalarVariable name="z_nom[2]" valueReference="32" description="nominal model z2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.7"/>
    </ScalarVariable>
    <ScalarVariable name="z_nom[3]" valueReference="33" description="nominal model z3" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="z_nom[4]" valueReference="34" description="nominal model z4" causality="parameter" variability="fixed" initial="exact">
      <Real start="3"/>
    </ScalarVariable>
    <ScalarVariable name="z_nom[5]" valueReference="35" description="nominal model z5" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.8"/>
    </ScalarVariable>
    <ScalarVariable name="g" valueReference="36" description="gravity of the nominal model" causality="parameter" variability="fixed" initial="exact">
      <Real start="9.800000000000001" unit="m/s2"/>
    </ScalarVariable>
    <ScalarVariable name="w_in[1]" valueReference="37" description="wave received, joint 1" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="w_in[2]" valueReference="38" description="wave received, joint 2" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <ScalarVariable name="E_in" valueReference="39" description="the other end's E_sent, as received" causality="input" variability="continuous">
      <Real start="0" unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="w_out[1]" valueReference="40" description="wave sent, joint 1" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="w_out[2]" valueReference="41" description="wave sent, joint 2" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="E_sent" valueReference="42" description="energy of the waves sent so far" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="E_port" valueReference="43" description="energy that has flowed into the channel at this port" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="E_obs" valueReference="44" description="passivity observer of the incoming direction: E_in - energy let out" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <ScalarVariable name="E_pc" valueReference="45" description="energy dissipated by the passivity controller" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="14" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="15" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="16" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="17" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="18" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="19" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="20" dependencies=""/>
      <Unknown index="21" dependencies=""/>
      <Unknown index="23" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="41" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="42" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="43" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="44" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="45" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
      <Unknown index="46" dependencies="1 2 3 4 5 6 7 8 9 10 11 12 13 38 39 40"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="23"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>