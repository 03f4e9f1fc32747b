<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="Fmi2Example" guid="{fa4d17de-c954-c365-7728-391eaf6ec98d}" description="Stochastic Dahlquist test model dx = (-k x + u) dt + sigma dW (fmi2-export example)" generationTool="cavity-QED feedback FMUs (model-description 0.1.0)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="Fmi2Example" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="1/s">
      <BaseUnit s="-1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Method" description="Integration method">
      <Enumeration>
        <Item name="explicitEuler" value="1" description="Euler-Maruyama"/>
        <Item name="exact" value="2" description="Exact Ornstein-Uhlenbeck transition"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logEvents" description="Model events (parameter checks, early end, initialisation)"/>
    <Category name="logStatusWarning" description="Messages of calls returning fmi2Warning"/>
    <Category name="logStatusDiscard" description="Messages of calls returning fmi2Discard"/>
    <Category name="logStatusError" description="Messages of calls returning fmi2Error"/>
    <Category name="logStatusFatal" description="Messages of calls returning fmi2Fatal"/>
    <Category name="logCalls" description="Every fmi2 function call with its arguments"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="0.001" stepSize="1e-6"/>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="time" valueReference="0" description="Simulation time" causality="independent" variability="continuous">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="k" valueReference="1" description="Decay rate k" causality="parameter" variability="fixed" initial="exact">
      <Real unit="1/s" min="1e-6" max="1000000000" start="1000"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="x0" valueReference="2" description="Initial value x(t0)" causality="parameter" variability="fixed" initial="exact">
      <Real start="1"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="sigma" valueReference="3" description="Noise amplitude sigma (tunable)" causality="parameter" variability="tunable" initial="exact">
      <Real min="0" start="0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="seed" valueReference="4" description="Seed of the ChaCha8 noise stream" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" start="1"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="method" valueReference="5" description="Integration method" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Method" start="2"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="end_early" valueReference="6" description="End the simulation at t_end (fmi2Discard + fmi2Terminated)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="false"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="t_end" valueReference="7" description="Time of the early end" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="0.0005"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="u" valueReference="8" description="Drive u &lt;&quot;input&quot;&gt; &amp; more" causality="input" variability="continuous">
      <Real unit="1/s" min="-1000000" max="1000000" start="0"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="x" valueReference="9" description="State x" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="steps" valueReference="10" description="Number of completed steps" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="below_half" valueReference="11" description="x &lt; x0/2" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="tau" valueReference="12" description="Time constant 1/k" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="panic_at_step" valueReference="13" description="Test hook: panic inside step number n to exercise the panic guard (0: never)" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
