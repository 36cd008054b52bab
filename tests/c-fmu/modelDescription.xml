<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="lag"
  guid="{a5bd2b3c-7f0e-4c1f-9f4e-0c1a9b7e1d01}"
  description="First-order lag dx/dt = -k x + u, y = x + d u (hand-written C test FMU)"
  generationTool="hand-written"
  generationDateAndTime="2024-01-01T00:00:00Z"
  variableNamingConvention="flat"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="lag"
    canHandleVariableCommunicationStepSize="true"
    canNotUseMemoryManagementFunctions="false"/>
  <UnitDefinitions>
    <Unit name="1/s"/>
  </UnitDefinitions>
  <DefaultExperiment startTime="0" stopTime="2" stepSize="0.01"/>
  <ModelVariables>
    <!-- 1 --><ScalarVariable name="x" valueReference="0" causality="output" variability="continuous" initial="calculated" description="state"><Real/></ScalarVariable>
    <!-- 2 --><ScalarVariable name="y" valueReference="1" causality="output" variability="continuous" initial="calculated" description="x + d u"><Real/></ScalarVariable>
    <!-- 3 --><ScalarVariable name="u" valueReference="2" causality="input" variability="continuous" description="input"><Real start="0"/></ScalarVariable>
    <!-- 4 --><ScalarVariable name="k" valueReference="3" causality="parameter" variability="fixed" initial="exact" description="rate"><Real start="1" unit="1/s" min="0" max="100"/></ScalarVariable>
    <!-- 5 --><ScalarVariable name="x0" valueReference="4" causality="parameter" variability="fixed" initial="exact" description="initial state"><Real start="1"/></ScalarVariable>
    <!-- 6 --><ScalarVariable name="d" valueReference="5" causality="parameter" variability="fixed" initial="exact" description="feedthrough gain"><Real start="0.5"/></ScalarVariable>
    <!-- 7 --><ScalarVariable name="fail_at" valueReference="6" causality="parameter" variability="fixed" initial="exact" description="fail a step ending after this time (negative: never)"><Real start="-1"/></ScalarVariable>
    <!-- 8 --><ScalarVariable name="count" valueReference="7" causality="output" variability="discrete" initial="calculated" description="steps done"><Integer/></ScalarVariable>
    <!-- 9 --><ScalarVariable name="positive" valueReference="8" causality="output" variability="discrete" initial="calculated" description="x &gt; 0"><Boolean/></ScalarVariable>
    <!-- 10 --><ScalarVariable name="label" valueReference="9" causality="parameter" variability="fixed" initial="exact"><String start="lag"/></ScalarVariable>
    <!-- 11 --><ScalarVariable name="n_in" valueReference="10" causality="input" variability="discrete"><Integer start="0"/></ScalarVariable>
    <!-- 12 --><ScalarVariable name="n_out" valueReference="11" causality="output" variability="discrete" initial="calculated" description="n_in + count"><Integer/></ScalarVariable>
    <!-- 13 --><ScalarVariable name="flag_in" valueReference="12" causality="input" variability="discrete"><Boolean start="false"/></ScalarVariable>
    <!-- 14 --><ScalarVariable name="flag_out" valueReference="13" causality="output" variability="discrete" initial="calculated" description="flag_in"><Boolean/></ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies=""/>
      <Unknown index="2" dependencies="3"/>
      <Unknown index="8" dependencies=""/>
      <Unknown index="9" dependencies=""/>
      <Unknown index="12" dependencies="11"/>
      <Unknown index="14" dependencies="13"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="12"/>
      <Unknown index="14"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
