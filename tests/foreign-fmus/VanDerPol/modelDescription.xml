<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Van der Pol oscillator"
  guid="{8c4e810f-3df3-4a00-8276-176fa3c9f9e0}"
  description="Van der Pol oscillator (relaxation oscillations for large mu)"
  generationTool="OpenModelica Compiler OMCompiler v1.22.1"
  generationDateAndTime="2024-02-01T10:12:44Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="VanDerPol"
    needsExecutionTool="false"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canRunAsynchronuously = "false"
    canBeInstantiatedOnlyOncePerProcess="false"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false">
  </CoSimulation>
  <LogCategories>
    <Category name="logEvents" description="logEvents" />
    <Category name="logSingularLinearSystems" description="logSingularLinearSystems" />
    <Category name="logNonlinearSystems" description="logNonlinearSystems" />
    <Category name="logDynamicStateSelection" description="logDynamicStateSelection" />
    <Category name="logStatusWarning" description="logStatusWarning" />
    <Category name="logStatusDiscard" description="logStatusDiscard" />
    <Category name="logStatusError" description="logStatusError" />
    <Category name="logStatusFatal" description="logStatusFatal" />
    <Category name="logStatusPending" description="logStatusPending" />
    <Category name="logAll" description="logAll" />
    <Category name="logFmi2Call" description="logFmi2Call" />
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="20.0" tolerance="1e-06" stepSize="0.04"/>
  <ModelVariables>
  <!-- Index of variable = "1" -->
  <ScalarVariable
    name="x0"
    valueReference="0"
    description="first state"
    variability="continuous"
    causality="output"
    initial="exact">
    <Real start="2.0"/>
  </ScalarVariable>
  <!-- Index of variable = "2" -->
  <ScalarVariable
    name="x1"
    valueReference="1"
    description="second state"
    variability="continuous"
    causality="output"
    initial="exact">
    <Real start="0.0"/>
  </ScalarVariable>
  <!-- Index of variable = "3" -->
  <ScalarVariable
    name="der(x0)"
    valueReference="2"
    variability="continuous"
    causality="local"
    initial="calculated">
    <Real derivative="1"/>
  </ScalarVariable>
  <!-- Index of variable = "4" -->
  <ScalarVariable
    name="der(x1)"
    valueReference="3"
    variability="continuous"
    causality="local"
    initial="calculated">
    <Real derivative="2"/>
  </ScalarVariable>
  <!-- Index of variable = "5" -->
  <ScalarVariable
    name="mu"
    valueReference="4"
    description="damping"
    variability="fixed"
    causality="parameter"
    initial="exact">
    <Real start="1.0"/>
  </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="" dependenciesKind="" />
      <Unknown index="2" dependencies="" dependenciesKind="" />
    </Outputs>
    <Derivatives>
      <Unknown index="3" dependencies="2" dependenciesKind="dependent" />
      <Unknown index="4" dependencies="1 2" dependenciesKind="dependent dependent" />
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3" dependencies="2" dependenciesKind="dependent" />
      <Unknown index="4" dependencies="1 2 5" dependenciesKind="dependent dependent dependent" />
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
