<?xml version="1.0" encoding="UTF-8"?>
<!-- DelayChannelC: the interface of the pythonfmu DelayChannel (same names, types, units, starts and value references),
     implemented in C (delay_channel.c), both modes; the bundled traces are in resources/traces. -->
<fmiModelDescription fmiVersion="2.0" modelName="DelayChannelC" guid="{5d2b8e17-9c4a-4e0f-a3b6-71f0c2d9e845}"
  description="Network channel for 6 signals: time-varying delay, or packets with jitter, loss and trace replay, in C" author="teleop-cosim"
  generationTool="teleop-cosim (hand-written C)" variableNamingConvention="structured" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="DelayChannelC" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="true" canSerializeFMUstate="true" canNotUseMemoryManagementFunctions="true"/>
  <UnitDefinitions>
    <Unit name="1/s"/>
    <Unit name="rad/s"/>
    <Unit name="s"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="ChannelMode" description="How the channel carries its signal.">
      <Enumeration>
        <Item name="continuous" value="0" description="y(t) = u(t - d(t)), interpolated between samples"/>
        <Item name="packet" value="1" description="packets sent every send_period, each with its own delay"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="DelayKind" description="The base delay.">
      <Enumeration>
        <Item name="constant" value="0" description="d0"/>
        <Item name="sum_of_sines" value="1" description="d0 + sum a_i sin(w_i t)"/>
        <Item name="trace" value="2" description="replayed from a trace (packet mode)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="JitterKind" description="The random extra delay of a packet (teleopmodels.network.Jitter).">
      <Enumeration>
        <Item name="none" value="0" description="no jitter"/>
        <Item name="uniform" value="1" description="uniform on [0, jitter_scale]"/>
        <Item name="normal" value="2" description="normal of mean jitter_mean and deviation jitter_scale, redrawn until &gt;= 0"/>
        <Item name="gamma" value="3" description="gamma of shape jitter_shape and scale jitter_scale"/>
        <Item name="pareto" value="4" description="Lomax (Pareto II): jitter_scale (U^(-1/jitter_shape) - 1)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="LossKind" description="Packet loss (teleopmodels.network.Loss).">
      <Enumeration>
        <Item name="none" value="0" description="no loss"/>
        <Item name="bernoulli" value="1" description="each packet lost with probability loss_rate"/>
        <Item name="gilbert_elliott" value="2" description="bursts: a two-state chain (ge_p, ge_r) losing ge_loss_good or ge_loss_bad"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <ModelVariables>
    <ScalarVariable name="mode" valueReference="0" description="How the channel carries its signal." causality="parameter" variability="fixed" initial="exact"><Enumeration declaredType="ChannelMode" start="0"/></ScalarVariable>
    <ScalarVariable name="delay_kind" valueReference="1" description="The base delay." causality="parameter" variability="fixed" initial="exact"><Enumeration declaredType="DelayKind" start="1"/></ScalarVariable>
    <ScalarVariable name="d0" valueReference="2" description="constant part of the delay" causality="parameter" variability="tunable" initial="exact"><Real start="0.2" unit="s"/></ScalarVariable>
    <ScalarVariable name="a[1]" valueReference="3" description="amplitude of sine 1" causality="parameter" variability="fixed" initial="exact"><Real start="0.05" unit="s"/></ScalarVariable>
    <ScalarVariable name="a[2]" valueReference="4" description="amplitude of sine 2" causality="parameter" variability="fixed" initial="exact"><Real start="0.06" unit="s"/></ScalarVariable>
    <ScalarVariable name="a[3]" valueReference="5" description="amplitude of sine 3" causality="parameter" variability="fixed" initial="exact"><Real start="0.02" unit="s"/></ScalarVariable>
    <ScalarVariable name="w[1]" valueReference="6" description="angular frequency of sine 1" causality="parameter" variability="fixed" initial="exact"><Real start="1" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="w[2]" valueReference="7" description="angular frequency of sine 2" causality="parameter" variability="fixed" initial="exact"><Real start="3" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="w[3]" valueReference="8" description="angular frequency of sine 3" causality="parameter" variability="fixed" initial="exact"><Real start="6" unit="rad/s"/></ScalarVariable>
    <ScalarVariable name="y0[1]" valueReference="9" description="output 1 before the first sample or packet arrives" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y0[2]" valueReference="10" description="output 2 before the first sample or packet arrives" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y0[3]" valueReference="11" description="output 3 before the first sample or packet arrives" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y0[4]" valueReference="12" description="output 4 before the first sample or packet arrives" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y0[5]" valueReference="13" description="output 5 before the first sample or packet arrives" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y0[6]" valueReference="14" description="output 6 before the first sample or packet arrives" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="send_period" valueReference="15" description="packet mode: time between two packets" causality="parameter" variability="fixed" initial="exact"><Real start="0.001" unit="s"/></ScalarVariable>
    <ScalarVariable name="seed" valueReference="16" description="packet mode: seed of the jitter and loss random stream" causality="parameter" variability="fixed" initial="exact"><Integer start="1"/></ScalarVariable>
    <ScalarVariable name="jitter_kind" valueReference="17" description="packet mode: the random extra delay of a packet" causality="parameter" variability="fixed" initial="exact"><Enumeration declaredType="JitterKind" start="0"/></ScalarVariable>
    <ScalarVariable name="jitter_mean" valueReference="18" description="mean of the normal jitter" causality="parameter" variability="tunable" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="jitter_scale" valueReference="19" description="uniform width, normal std, gamma or Pareto scale" causality="parameter" variability="tunable" initial="exact"><Real start="0" unit="s"/></ScalarVariable>
    <ScalarVariable name="jitter_shape" valueReference="20" description="gamma or Pareto shape" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="loss_kind" valueReference="21" description="packet mode: packet loss" causality="parameter" variability="fixed" initial="exact"><Enumeration declaredType="LossKind" start="0"/></ScalarVariable>
    <ScalarVariable name="loss_rate" valueReference="22" description="Bernoulli loss probability" causality="parameter" variability="tunable" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ge_p" valueReference="23" description="Gilbert-Elliott: probability good -&gt; bad, per packet" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ge_r" valueReference="24" description="Gilbert-Elliott: probability bad -&gt; good, per packet" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="ge_loss_good" valueReference="25" description="Gilbert-Elliott: loss probability in the good state" causality="parameter" variability="fixed" initial="exact"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="ge_loss_bad" valueReference="26" description="Gilbert-Elliott: loss probability in the bad state" causality="parameter" variability="fixed" initial="exact"><Real start="1"/></ScalarVariable>
    <ScalarVariable name="trace" valueReference="27" description="trace CSV (send_time,delay): a bundled trace name or a path" causality="parameter" variability="fixed" initial="exact"><String start=""/></ScalarVariable>
    <ScalarVariable name="rate_filter" valueReference="28" description="packet mode: time constant of the d' and d'' estimates" causality="parameter" variability="fixed" initial="exact"><Real start="0.1" unit="s"/></ScalarVariable>
    <ScalarVariable name="u[1]" valueReference="29" description="sent signal 1" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="u[2]" valueReference="30" description="sent signal 2" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="u[3]" valueReference="31" description="sent signal 3" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="u[4]" valueReference="32" description="sent signal 4" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="u[5]" valueReference="33" description="sent signal 5" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="u[6]" valueReference="34" description="sent signal 6" causality="input" variability="continuous"><Real start="0"/></ScalarVariable>
    <ScalarVariable name="y[1]" valueReference="35" description="received signal 1" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="y[2]" valueReference="36" description="received signal 2" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="y[3]" valueReference="37" description="received signal 3" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="y[4]" valueReference="38" description="received signal 4" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="y[5]" valueReference="39" description="received signal 5" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="y[6]" valueReference="40" description="received signal 6" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="delay" valueReference="41" description="age of the sample or packet being output" causality="output" variability="continuous" initial="calculated"><Real unit="s"/></ScalarVariable>
    <ScalarVariable name="delay_rate" valueReference="42" description="d' (packet mode: estimated from the packets)" causality="output" variability="continuous" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="delay_accel" valueReference="43" description="d'' (packet mode: estimated from the packets)" causality="output" variability="continuous" initial="calculated"><Real unit="1/s"/></ScalarVariable>
    <ScalarVariable name="next_event_time" valueReference="44" description="next send or delivery (inf: none)" causality="output" variability="discrete" initial="calculated"><Real unit="s"/></ScalarVariable>
    <ScalarVariable name="packets_sent" valueReference="45" description="packets sent so far (packet mode)" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="packets_delivered" valueReference="46" description="packets delivered and output so far (packet mode)" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="packets_lost" valueReference="47" description="packets lost so far (packet mode)" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="packets_stale" valueReference="48" description="packets dropped on arrival: older than the packet held so far (packet mode)" causality="output" variability="discrete" initial="calculated"><Real/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="36" dependencies=""/>
      <Unknown index="37" dependencies=""/>
      <Unknown index="38" dependencies=""/>
      <Unknown index="39" dependencies=""/>
      <Unknown index="40" dependencies=""/>
      <Unknown index="41" dependencies=""/>
      <Unknown index="42" dependencies=""/>
      <Unknown index="43" dependencies=""/>
      <Unknown index="44" dependencies=""/>
      <Unknown index="45" dependencies=""/>
      <Unknown index="46" dependencies=""/>
      <Unknown index="47" dependencies=""/>
      <Unknown index="48" dependencies=""/>
      <Unknown index="49" dependencies=""/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
