<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="3.0"
  modelName="Oscillator3"
  description="A damped, driven oscillator in C: semi-implicit Euler substeps of 1/10 of the communication step"
  generationTool="hand-written for the test suite"
  instantiationToken="{5c6a1e0e-3b5f-4d8e-9f1a-0d1e2f3a4b5c}">

  <CoSimulation
    modelIdentifier="Oscillator3"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUState="true"
    canSerializeFMUState="true"/>

  <UnitDefinitions>
    <Unit name="m"><BaseUnit m="1"/></Unit>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/></Unit>
  </UnitDefinitions>

  <TypeDefinitions>
    <Float64Type name="Position" quantity="Length" unit="m"/>
    <EnumerationType name="Integrator">
      <Item name="symplectic" value="1" description="semi-implicit Euler"/>
      <Item name="explicit" value="2" description="explicit Euler"/>
    </EnumerationType>
  </TypeDefinitions>

  <LogCategories>
    <Category name="logEvents"/>
    <Category name="logStatusError"/>
  </LogCategories>

  <DefaultExperiment startTime="0" stopTime="0.01" stepSize="1e-4"/>

  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="k" valueReference="1" causality="parameter" variability="fixed" start="4e6" description="stiffness per mass"/>
    <Float64 name="c" valueReference="2" causality="parameter" variability="tunable" start="200" description="damping per mass"/>
    <Float64 name="x0" valueReference="3" declaredType="Position" causality="parameter" variability="fixed" start="1e-3"/>
    <Float64 name="u" valueReference="4" causality="input" variability="continuous" start="0" description="force per mass"/>
    <Enumeration name="integrator" valueReference="5" declaredType="Integrator" causality="parameter" variability="fixed" start="1"/>
    <Float64 name="x" valueReference="6" declaredType="Position" causality="output" variability="continuous" initial="exact" start="1e-3"/>
    <Float64 name="v" valueReference="7" unit="m/s" causality="output" variability="continuous" initial="exact" start="0"/>
    <Int32 name="steps" valueReference="8" causality="output" variability="discrete" initial="exact" start="0"/>
    <Boolean name="right" valueReference="9" causality="output" variability="discrete" initial="exact" start="true" description="x > 0"/>
    <String name="label" valueReference="10" causality="parameter" variability="fixed">
      <Start value="osc"/>
    </String>
    <Float32 name="x_single" valueReference="11" causality="output" variability="continuous" initial="calculated" description="x in single precision (a type the composer does not serve)"/>
  </ModelVariables>

  <ModelStructure>
    <Output valueReference="6"/>
    <Output valueReference="7"/>
    <Output valueReference="8"/>
    <Output valueReference="9"/>
    <Output valueReference="11"/>
    <InitialUnknown valueReference="11"/>
  </ModelStructure>

</fmiModelDescription>
