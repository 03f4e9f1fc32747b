<?xml version="1.0" encoding="utf-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="TolerancePrinter" guid="{d41d8cd9-8f00-3204-a980-0998ecf8427e}" description="Outputs what fmi2SetupExperiment and fmi2DoStep received" generationTool="MapleSim 2023.1 (imitation)" generationDateAndTime="2024-05-21T08:15:00Z" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="TolerancePrinter" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canNotUseMemoryManagementFunctions="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
      <DisplayUnit name="ms" factor="1000"/>
    </Unit>
  </UnitDefinitions>
  <LogCategories>
    <Category name="logAll" description="all messages"/>
  </LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" tolerance="1e-5" stepSize="0.01"/>
  <ModelVariables>
    <ScalarVariable name="tolerance" valueReference="0" description="tolerance given to fmi2SetupExperiment (0 if none)" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <ScalarVariable name="startTime" valueReference="1" description="startTime given to fmi2SetupExperiment" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="stopTime" valueReference="2" description="stopTime given to fmi2SetupExperiment (0 if none)" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="lastCommunicationPoint" valueReference="3" description="currentCommunicationPoint of the last fmi2DoStep" causality="output" variability="discrete" initial="calculated">
      <Real unit="s" displayUnit="ms"/>
    </ScalarVariable>
    <ScalarVariable name="lastStepSize" valueReference="4" description="communicationStepSize of the last fmi2DoStep" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <ScalarVariable name="toleranceDefined" valueReference="0" description="toleranceDefined given to fmi2SetupExperiment" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <ScalarVariable name="stopTimeDefined" valueReference="1" description="stopTimeDefined given to fmi2SetupExperiment" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="1"/>
      <Unknown index="2"/>
      <Unknown index="3"/>
      <Unknown index="4"/>
      <Unknown index="5"/>
      <Unknown index="6"/>
      <Unknown index="7"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
