<?xml version="1.0" encoding="UTF-8"?>
<!-- OperatorC: the interface of the pythonfmu Operator (same names, units, starts and value references),
     implemented in C (operator.c). -->
<fmiModelDescription fmiVersion="2.0" modelName="OperatorC" guid="{3f0c9a52-6d1e-4b7a-8c2f-5e9d1b7a4c30}"
  description="Human operator force as a schedule of rectangular pulses, in C" author="teleop-cosim"
  generationTool="teleop-cosim (hand-written C)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="OperatorC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="N"/>
    <Unit name="s"/>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="start[1]" valueReference="0" description="start of pulse 1" causality="parameter" variability="fixed" initial="exact"><Real start="10" unit="s"/></ScalarVariable>
    <ScalarVariable name="end[1]" valueReference="1" description="end of pulse 1 (excluded)" causality="parameter" variability="fixed" initial="exact"><Real start="12" unit="s"/></ScalarVariable>
    <ScalarVariable name="Fx[1]" valueReference="2" description="x force of pulse 1" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="Fy[1]" valueReference="3" description="y force of pulse 1" causality="parameter" variability="fixed" initial="exact"><Real start="30" unit="N"/></ScalarVariable>
    <ScalarVariable name="start[2]" valueReference="4" description="start of pulse 2" causality="parameter" variability="fixed" initial="exact"><Real start="20" unit="s"/></ScalarVariable>
    <ScalarVariable name="end[2]" valueReference="5" description="end of pulse 2 (excluded)" causality="parameter" variability="fixed" initial="exact"><Real start="22" unit="s"/></ScalarVariable>
    <ScalarVariable name="Fx[2]" valueReference="6" description="x force of pulse 2" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="Fy[2]" valueReference="7" description="y force of pulse 2" causality="parameter" variability="fixed" initial="exact"><Real start="40" unit="N"/></ScalarVariable>
    <ScalarVariable name="start[3]" valueReference="8" description="start of pulse 3" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="end[3]" valueReference="9" description="end of pulse 3 (excluded)" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="Fx[3]" valueReference="10" description="x force of pulse 3" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="Fy[3]" valueReference="11" description="y force of pulse 3" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="start[4]" valueReference="12" description="start of pulse 4" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="end[4]" valueReference="13" description="end of pulse 4 (excluded)" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="Fx[4]" valueReference="14" description="x force of pulse 4" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="Fy[4]" valueReference="15" description="y force of pulse 4" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="start[5]" valueReference="16" description="start of pulse 5" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="end[5]" valueReference="17" description="end of pulse 5 (excluded)" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="Fx[5]" valueReference="18" description="x force of pulse 5" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="Fy[5]" valueReference="19" description="y force of pulse 5" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="start[6]" valueReference="20" description="start of pulse 6" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="end[6]" valueReference="21" description="end of pulse 6 (excluded)" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="Fx[6]" valueReference="22" description="x force of pulse 6" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="Fy[6]" valueReference="23" description="y force of pulse 6" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="start[7]" valueReference="24" description="start of pulse 7" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="end[7]" valueReference="25" description="end of pulse 7 (excluded)" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="Fx[7]" valueReference="26" description="x force of pulse 7" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="Fy[7]" valueReference="27" description="y force of pulse 7" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="start[8]" valueReference="28" description="start of pulse 8" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="end[8]" valueReference="29" description="end of pulse 8 (excluded)" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="Fx[8]" valueReference="30" description="x force of pulse 8" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="Fy[8]" valueReference="31" description="y force of pulse 8" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="F[1]" valueReference="32" description="operator force on the master tip, x" causality="output" variability="discrete" initial="calculated"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="F[2]" valueReference="33" description="operator force on the master tip, y" causality="output" variability="discrete" initial="calculated"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="next_event_time" valueReference="34" description="next pulse edge (inf: none)" causality="output" variability="discrete" initial="calculated"><Real unit="s"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
