<?xml version="1.0" encoding="UTF-8"?>
<!-- A network-like model: per-agent vectors whose length is a structural parameter. -->
<fmiModelDescription fmiVersion="3.0" modelName="Arrays" instantiationToken="{8c4e810f-3df3-4a00-8276-176fa3c9f000}" variableNamingConvention="structured">
  <CoSimulation modelIdentifier="arrays_fmu" canHandleVariableCommunicationStepSize="true" fixedInternalStepSize="0.001"/>
  <TypeDefinitions>
    <EnumerationType name="Mode">
      <Item name="off" value="1"/>
      <Item name="on" value="2" description="Running"/>
    </EnumerationType>
  </TypeDefinitions>
  <DefaultExperiment startTime="0" stopTime="10" stepSize="0.1"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <UInt64 name="n" valueReference="1" causality="structuralParameter" variability="fixed" start="3" min="1" description="Number of agents"/>
    <UInt64 name="dims" valueReference="2" causality="structuralParameter" variability="tunable" start="2"/>
    <Float64 name="gain" valueReference="3" causality="parameter" variability="tunable" start="1 0 0 1 0.5 0.5">
      <Dimension valueReference="1"/>
      <Dimension valueReference="2"/>
    </Float64>
    <Float32 name="u" valueReference="4" causality="input" start="0.1 0.2 0.3">
      <Dimension valueReference="1"/>
    </Float32>
    <Float64 name="y" valueReference="5" causality="output">
      <Dimension valueReference="1"/>
    </Float64>
    <Int32 name="counts" valueReference="6" causality="output" variability="discrete">
      <Dimension start="4"/>
    </Int32>
    <Boolean name="enabled" valueReference="7" causality="parameter" variability="fixed" start="true false">
      <Dimension start="2"/>
    </Boolean>
    <String name="labels" valueReference="8" causality="parameter" variability="fixed">
      <Dimension start="2"/>
      <Start value="left"/>
      <Start value="right wing"/>
    </String>
    <Binary name="blob" valueReference="9" causality="parameter" variability="fixed">
      <Start value="0aff"/>
    </Binary>
    <Enumeration name="mode" valueReference="10" causality="parameter" variability="tunable" declaredType="Mode" start="2"/>
    <Int8 name="offset" valueReference="11" causality="parameter" variability="fixed" start="-128" max="0"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="5" dependencies="4" dependenciesKind="dependent"/>
    <Output valueReference="6" dependencies=""/>
    <InitialUnknown valueReference="5" dependencies="4 3"/>
    <InitialUnknown valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>
