<?xml version="1.0" encoding="UTF-8"?>
<!-- HandOperatorC: the interface of the pythonfmu HandOperator (same names, units, starts and value
     references), implemented in C (hand_operator.c). -->
<fmiModelDescription fmiVersion="2.0" modelName="HandOperatorC" guid="{98ca5fca-6f0d-4c32-ac7a-527c9f69f2ec}"
  description="Human operator: hand impedance tracking a reference hand trajectory, in C" author="teleop-cosim"
  generationTool="teleop-cosim (hand-written C)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="HandOperatorC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="N"/>
    <Unit name="N.s/m"/>
    <Unit name="N/m"/>
    <Unit name="kg"/>
    <Unit name="m"/>
    <Unit name="rad"/>
    <Unit name="rad/s"/>
    <Unit name="s"/>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="m" valueReference="0" description="hand mass" causality="parameter" variability="fixed" initial="exact">
      <Real start="1.5" unit="kg"/>
    </ScalarVariable>
    <ScalarVariable name="k" valueReference="1" description="muscle stiffness to the reference" causality="parameter" variability="fixed" initial="exact">
      <Real start="300" unit="N/m"/>
    </ScalarVariable>
    <ScalarVariable name="b" valueReference="2" description="muscle damping to the reference" causality="parameter" variability="fixed" initial="exact">
      <Real start="15" unit="N.s/m"/>
    </ScalarVariable>
    <ScalarVariable name="kg" valueReference="3" description="grip stiffness to the master tip" causality="parameter" variability="fixed" initial="exact">
      <Real start="2000" unit="N/m"/>
    </ScalarVariable>
    <ScalarVariable name="bg" valueReference="4" description="grip damping to the master tip" causality="parameter" variability="fixed" initial="exact">
      <Real start="20" unit="N.s/m"/>
    </ScalarVariable>
    <ScalarVariable name="l1" valueReference="5" description="master link 1 length" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.87" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="l2" valueReference="6" description="master link 2 length" causality="parameter" variability="fixed" initial="exact">
      <Real start="0.76" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="substeps" valueReference="7" description="RK4 substeps per step" causality="parameter" variability="fixed" initial="exact">
      <Integer start="1"/>
    </ScalarVariable>
    <ScalarVariable name="moves" valueReference="8" description="number of reference moves used (0 to 4)" causality="parameter" variability="fixed" initial="exact">
      <Integer start="0"/>
    </ScalarVariable>
    <ScalarVariable name="move_start[1]" valueReference="9" description="start of move 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="move_duration[1]" valueReference="10" description="duration of move 1 (0: a step)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="move_x[1]" valueReference="11" description="target x of move 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="move_y[1]" valueReference="12" description="target y of move 1" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="move_start[2]" valueReference="13" description="start of move 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="move_duration[2]" valueReference="14" description="duration of move 2 (0: a step)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="move_x[2]" valueReference="15" description="target x of move 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="move_y[2]" valueReference="16" description="target y of move 2" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="move_start[3]" valueReference="17" description="start of move 3" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="move_duration[3]" valueReference="18" description="duration of move 3 (0: a step)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="move_x[3]" valueReference="19" description="target x of move 3" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="move_y[3]" valueReference="20" description="target y of move 3" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="move_start[4]" valueReference="21" description="start of move 4" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="move_duration[4]" valueReference="22" description="duration of move 4 (0: a step)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1" unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="move_x[4]" valueReference="23" description="target x of move 4" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="move_y[4]" valueReference="24" description="target y of move 4" causality="parameter" variability="fixed" initial="exact">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="25" description="master joint position 1" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="26" description="master joint position 2" causality="input" variability="continuous">
      <Real start="0" unit="rad"/>
    </ScalarVariable>
    <ScalarVariable name="dq[1]" valueReference="27" description="master joint velocity 1" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="dq[2]" valueReference="28" description="master joint velocity 2" causality="input" variability="continuous">
      <Real start="0" unit="rad/s"/>
    </ScalarVariable>
    <ScalarVariable name="drag" valueReference="29" description="true: the reference is x_drag (a person's pointer), not the moves" causality="input" variability="discrete">
      <Boolean start="false"/>
    </ScalarVariable>
    <ScalarVariable name="x_drag[1]" valueReference="30" description="the reference while drag is true, x" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x_drag[2]" valueReference="31" description="the reference while drag is true, y" causality="input" variability="continuous">
      <Real start="0" unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="F[1]" valueReference="32" description="hand force on the master tip, x" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="F[2]" valueReference="33" description="hand force on the master tip, y" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <ScalarVariable name="x_hand[1]" valueReference="34" description="hand position, x" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x_hand[2]" valueReference="35" description="hand position, y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x_ref[1]" valueReference="36" description="reference hand position, x" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <ScalarVariable name="x_ref[2]" valueReference="37" description="reference hand position, y" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="33" dependencies="26 27 28 29 30 31 32"/>
      <Unknown index="34" dependencies="26 27 28 29 30 31 32"/>
      <Unknown index="35" dependencies="26 27 28 29 30 31 32"/>
      <Unknown index="36" dependencies="26 27 28 29 30 31 32"/>
      <Unknown index="37" dependencies="26 27 28 29 30 31 32"/>
      <Unknown index="38" dependencies="26 27 28 29 30 31 32"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>