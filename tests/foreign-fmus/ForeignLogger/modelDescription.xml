<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="ForeignLogger"
  guid="{f0e1d2c3-b4a5-4968-8776-5a4b3c2d1e0f}"
  description="Calls its logger with a foreign environment, no instance name and a garbage message"
  author="test author"
  version="0.3"
  generationTool="FMU SDK 2.0.4 (hand-written C)"
  numberOfEventIndicators="0">

<CoSimulation
  modelIdentifier="ForeignLogger"
  canHandleVariableCommunicationStepSize="true"/>

<LogCategories>
  <Category name="logEvents"/>
  <Category name="logStatusWarning"/>
  <Category name="logStatusError"/>
</LogCategories>

<DefaultExperiment startTime="0" stopTime="1" stepSize="0.1"/>

<ModelVariables>
  <ScalarVariable name="y" valueReference="0" description="k * time" causality="output" variability="continuous" initial="calculated">
     <Real/>
  </ScalarVariable>
  <ScalarVariable name="k" valueReference="1" description="slope" causality="parameter" variability="fixed" initial="exact">
     <Real start="2"/>
  </ScalarVariable>
  <ScalarVariable name="steps" valueReference="0" description="steps taken" causality="output" variability="discrete" initial="calculated">
     <Integer/>
  </ScalarVariable>
  <ScalarVariable name="garbage" valueReference="0" description="log one message through a garbage pointer" causality="parameter" variability="fixed" initial="exact">
     <Boolean start="true"/>
  </ScalarVariable>
</ModelVariables>

<ModelStructure>
  <Outputs>
    <Unknown index="1"/>
    <Unknown index="3"/>
  </Outputs>
  <InitialUnknowns>
    <Unknown index="1" dependencies="2"/>
    <Unknown index="3" dependencies=""/>
  </InitialUnknowns>
</ModelStructure>

</fmiModelDescription>
