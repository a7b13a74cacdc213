<?xml version="1.0" encoding="UTF-8"?>
<!-- TwoLinkArmC: the interface of the pythonfmu TwoLinkArm (same names, units, starts), implemented in C (two_link_arm.c).
     Value references are the enum of two_link_arm.c, in this order. -->
<fmiModelDescription fmiVersion="2.0" modelName="TwoLinkArmC" guid="{8c4e1f3a-6b7d-4f2e-9a51-2d3c7e0b9f14}"
  description="2-DOF planar arm with friction and time-varying model uncertainty (RK4), in C" author="teleop-cosim"
  generationTool="teleop-cosim (hand-written C)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TwoLinkArmC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="N"/>
    <Unit name="N.m"/>
    <Unit name="N.m.s/rad"/>
    <Unit name="kg"/>
    <Unit name="m"/>
    <Unit name="m/s2"/>
    <Unit name="rad"/>
    <Unit name="rad/s"/>
    <Unit name="rad/s2"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="ArmAcceleration" description="What the arm publishes as ddq after doStep(t, h).">
      <Enumeration>
        <Item name="end_of_step" value="0" description="q'' at t + h with the inputs held"/>
        <Item name="step_average" value="1" description="(q'(t + h) - q'(t)) / h"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Uncertainty" description="The time-varying model uncertainty of the arm (teleopmodels.arm.effective_z).">
      <Enumeration>
        <Item name="none" value="0" description="M, C and G of the true parameters"/>
        <Item name="additive" value="1" description="M = M(z_true) + aM sin(wM t) M(z_nom), likewise C and G (MODEL-NOTES default)"/>
        <Item name="literal" value="2" description="M = (1 + aM sin(wM t)) M(z_nom), likewise C and G (the paper's eq. (2) as printed)"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="m1" valueReference="0" description="mass of link 1" causality="parameter" variability="fixed" initial="exact"><Real start="2.51" unit="kg"/></ScalarVariable>
    <ScalarVariable name="m2" valueReference="1" description="mass of link 2" causality="parameter" variability="fixed" initial="exact"><Real start="1.32" unit="kg"/></ScalarVariable>
    <ScalarVariable name="l1" valueReference="2" description="length of link 1" causality="parameter" variability="fixed" initial="exact"><Real start="0.87" unit="m"/></ScalarVariable>
    <ScalarVariable name="l2" valueReference="3" description="length of link 2" causality="parameter" variability="fixed" initial="exact"><Real start="0.76" unit="m"/></ScalarVariable>
    <ScalarVariable name="g" valueReference="4" description="gravity, along -y" causality="parameter" variability="fixed" initial="exact"><Real start="9.8" unit="m/s2"/></ScalarVariable>
    <ScalarVariable name="fv[1]" valueReference="5" description="viscous friction, joint 1" causality="parameter" variability="fixed" initial="exact"><Real start="0.3" unit="N.m.s/rad"/></ScalarVariable>
    <ScalarVariable name="fv[2]" valueReference="6" description="viscous friction, joint 2" causality="parameter" variability="fixed" initial="exact"><Real start="0.3" unit="N.m.s/rad"/></ScalarVariable>
    <ScalarVariable name="fc[1]" valueReference="7" description="Coulomb friction, joint 1" causality="parameter" variability="fixed" initial="exact"><Real start="0.2" unit="N.m"/></ScalarVariable>
    <ScalarVariable name="fc[2]" valueReference="8" description="Coulomb friction, joint 2" causality="parameter" variability="fixed" initial="exact"><Real start="0.2" unit="N.m"/></ScalarVariable>
    <ScalarVariable name="uncertainty" valueReference="9" description="The time-varying model uncertainty of the arm (teleopmodels.arm.effective_z)." causality="parameter" variability="fixed" initial="exact"><Enumeration declaredType="Uncertainty" start="1"/></ScalarVariable>
    <ScalarVariable name="aM" valueReference="10" description="amplitude of the M term" causality="parameter" variability="fixed" initial="exact"><Real start="0.1"/></ScalarVariable>
    <ScalarVariable name="wM" valueReference="11" description="frequency of the M term" causality="parameter" variability="fixed" initial="exact"><Real start="2" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="aC" valueReference="12" description="amplitude of the C term" causality="parameter" variability="fixed" initial="exact"><Real start="0.08"/></ScalarVariable>
    <ScalarVariable name="wC" valueReference="13" description="frequency of the C term" causality="parameter" variability="fixed" initial="exact"><Real start="3" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="aG" valueReference="14" description="amplitude of the G term" causality="parameter" variability="fixed" initial="exact"><Real start="0.05"/></ScalarVariable>
    <ScalarVariable name="wG" valueReference="15" description="frequency of the G term" causality="parameter" variability="fixed" initial="exact"><Real start="3" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="z_nom[1]" valueReference="16" description="nominal z1 used by the uncertainty terms" causality="parameter" variability="fixed" initial="exact"><Real start="2.5"/></ScalarVariable>
    <ScalarVariable name="z_nom[2]" valueReference="17" description="nominal z2 used by the uncertainty terms" causality="parameter" variability="fixed" initial="exact"><Real start="0.7"/></ScalarVariable>
    <ScalarVariable name="z_nom[3]" valueReference="18" description="nominal z3 used by the uncertainty terms" causality="parameter" variability="fixed" initial="exact"><Real start="0.8"/></ScalarVariable>
    <ScalarVariable name="z_nom[4]" valueReference="19" description="nominal z4 used by the uncertainty terms" causality="parameter" variability="fixed" initial="exact"><Real start="3"/></ScalarVariable>
    <ScalarVariable name="z_nom[5]" valueReference="20" description="nominal z5 used by the uncertainty terms" causality="parameter" variability="fixed" initial="exact"><Real start="0.8"/></ScalarVariable>
    <ScalarVariable name="q0[1]" valueReference="21" description="initial position, joint 1" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="rad"/></ScalarVariable>
    <ScalarVariable name="q0[2]" valueReference="22" description="initial position, joint 2" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="rad"/></ScalarVariable>
    <ScalarVariable name="dq0[1]" valueReference="23" description="initial velocity, joint 1" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="dq0[2]" valueReference="24" description="initial velocity, joint 2" causality="parameter" variability="fixed" initial="exact"><Real start="0" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="substeps" valueReference="25" description="RK4 substeps per communication step" causality="parameter" variability="fixed" initial="exact"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="tau[1]" valueReference="26" description="joint torque, joint 1" causality="input" variability="continuous"><Real start="0" unit="N.m"/></ScalarVariable>
    <ScalarVariable name="tau[2]" valueReference="27" description="joint torque, joint 2" causality="input" variability="continuous"><Real start="0" unit="N.m"/></ScalarVariable>
    <ScalarVariable name="F[1]" valueReference="28" description="Cartesian tip force, x (applied as +J^T F)" causality="input" variability="continuous"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="F[2]" valueReference="29" description="Cartesian tip force, y (applied as +J^T F)" causality="input" variability="continuous"><Real start="0" unit="N"/></ScalarVariable>
    <ScalarVariable name="q[1]" valueReference="30" description="joint position 1" causality="output" variability="continuous" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="q[2]" valueReference="31" description="joint position 2" causality="output" variability="continuous" initial="calculated"><Real unit="rad"/></ScalarVariable>
    <ScalarVariable name="dq[1]" valueReference="32" description="joint velocity 1" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="dq[2]" valueReference="33" description="joint velocity 2" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="ddq[1]" valueReference="34" description="joint acceleration 1 over the last step, as ddq_mode says (0 at the start)" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s2"/></ScalarVariable>
    <ScalarVariable name="ddq[2]" valueReference="35" description="joint acceleration 2 over the last step, as ddq_mode says (0 at the start)" causality="output" variability="continuous" initial="calculated"><Real unit="rad/s2"/></ScalarVariable>
    <ScalarVariable name="ddq_mode" valueReference="36" description="What the arm publishes as ddq after doStep(t, h)." causality="parameter" variability="fixed" initial="exact"><Enumeration declaredType="ArmAcceleration" start="0"/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="31" dependencies=""/>
      <Unknown index="32" dependencies=""/>
      <Unknown index="33" dependencies=""/>
      <Unknown index="34" dependencies=""/>
      <Unknown index="35" dependencies=""/>
      <Unknown index="36" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="31"/>
      <Unknown index="32"/>
      <Unknown index="33"/>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
