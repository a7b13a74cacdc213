<?xml version="1.0" encoding="UTF-8"?>
<!-- EnvironmentC: the interface of the pythonfmu Environment (same names, units, starts and value references),
     implemented in C (environment.c). -->
<fmiModelDescription fmiVersion="2.0" modelName="EnvironmentC" guid="{a7e41c08-2b93-4f6d-b15e-8c0d2f9e7a61}"
  description="Slave environment: free space or a spring-damper wall, in C" author="teleop-cosim"
  generationTool="teleop-cosim (hand-written C)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="EnvironmentC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="N"/>
    <Unit name="N.s/m"/>
    <Unit name="N/m"/>
    <Unit name="m"/>
    <Unit name="rad"/>
    <Unit name="rad/s"/>
  </UnitDefinitions>
  <ModelVariables>
    <ScalarVariable name="wall" valueReference="0" description="false: free space; true: spring-damper wall" causality="parameter" variability="fixed" initial="exact"><Boolean start="false"/></ScalarVariable>
    <ScalarVariable name="n[1]" valueReference="1" description="wall normal (into the wall), x" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="n[2]" valueReference="2" description="wall normal (into the wall), y" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="c" valueReference="3" description="wall plane offset: n . x = c" causality="parameter" variability="fixed" initial="exact"><Real start="1.2" unit="m"/></ScalarVariable>
    <ScalarVariable name="k" valueReference="4" description="wall stiffness" causality="parameter" variability="fixed" initial="exact"><Real start="1000" unit="N/m"/></ScalarVariable>
    <ScalarVariable name="b" valueReference="5" description="wall damping" causality="parameter" variability="fixed" initial="exact"><Real start="10" unit="N.s/m"/></ScalarVariable>
    <ScalarVariable name="l1" valueReference="6" description="slave link 1 length" causality="parameter" variability="fixed" initial="exact"><Real start="0.87" unit="m"/></ScalarVariable>
    <ScalarVariable name="l2" valueReference="7" description="slave link 2 length" causality="parameter" variability="fixed" initial="exact"><Real start="0.76" unit="m"/></ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="8" description="slave joint position 1" causality="input" variability="continuous"><Real start="0" unit="rad"/></ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="9" description="slave joint position 2" causality="input" variability="continuous"><Real start="0" unit="rad"/></ScalarVariable>
    <ScalarVariable name="dq[1]" valueReference="10" description="slave joint velocity 1" causality="input" variability="continuous"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="dq[2]" valueReference="11" description="slave joint velocity 2" causality="input" variability="continuous"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="F[1]" valueReference="12" description="force on the slave tip, x (applied as +J^T F)" causality="output" variability="continuous" initial="calculated"><Real unit="N"/></ScalarVariable>
    <ScalarVariable name="F[2]" valueReference="13" description="force on the slave tip, y (applied as +J^T F)" causality="output" variability="continuous" initial="calculated"><Real unit="N"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="13" dependencies="9 10 11 12"/>
      <Unknown index="14" dependencies="9 10 11 12"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="13"/>
      <Unknown index="14"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
