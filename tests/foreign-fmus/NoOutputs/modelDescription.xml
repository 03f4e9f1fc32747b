<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
                     fmiVersion="2.0"
                     modelName="NoOutputs"
                     guid="{2b7f0d4c-93e1-4f6a-a8c5-0e9d7b3f1a26}"
                     description="A sink: two inputs, a parameter, no outputs"
                     author="ESI ITI GmbH (test imitation)"
                     version="1.0"
                     copyright="none"
                     license="public domain"
                     generationTool="SimulationX 4.3.1.70270"
                     generationDateAndTime="2023-11-05T16:40:02"
                     variableNamingConvention="flat"
                     numberOfEventIndicators="0">
    <CoSimulation modelIdentifier="NoOutputs"
                  needsExecutionTool="false"
                  canHandleVariableCommunicationStepSize="true"
                  canInterpolateInputs="false"
                  maxOutputDerivativeOrder="0"
                  canRunAsynchronuously="false"
                  canBeInstantiatedOnlyOncePerProcess="false"
                  canNotUseMemoryManagementFunctions="true"
                  canGetAndSetFMUstate="false"
                  canSerializeFMUstate="false"
                  providesDirectionalDerivative="false"/>
    <UnitDefinitions>
        <Unit name="degC">
            <BaseUnit K="1" offset="273.15"/>
            <DisplayUnit name="degF" factor="1.8" offset="32"/>
        </Unit>
        <Unit name="m">
            <BaseUnit m="1"/>
        </Unit>
    </UnitDefinitions>
    <TypeDefinitions>
        <SimpleType name="CelsiusTemperature">
            <Real quantity="CelsiusTemperature" unit="degC" displayUnit="degF" min="-273.15"/>
        </SimpleType>
    </TypeDefinitions>
    <DefaultExperiment startTime="0" stopTime="10" stepSize="0.01"/>
    <ModelVariables>
        <ScalarVariable name="u" valueReference="1" description="position to accumulate" causality="input" variability="continuous">
            <Real unit="m" start="0"/>
        </ScalarVariable>
        <ScalarVariable name="temp" valueReference="2" description="temperature to watch" causality="input" variability="continuous">
            <Real declaredType="CelsiusTemperature" start="20"/>
        </ScalarVariable>
        <ScalarVariable name="gain" valueReference="3" causality="parameter" variability="fixed" initial="exact">
            <Real start="1.5"/>
        </ScalarVariable>
        <ScalarVariable name="acc" valueReference="4" description="sum of gain*u*h" causality="local" variability="continuous" initial="calculated">
            <Real/>
        </ScalarVariable>
        <ScalarVariable name="temp_max" valueReference="5" description="largest temp seen" causality="local" variability="discrete" initial="calculated">
            <Real declaredType="CelsiusTemperature"/>
        </ScalarVariable>
        <ScalarVariable name="n" valueReference="6" description="steps taken" causality="local" variability="discrete" initial="calculated">
            <Integer/>
        </ScalarVariable>
    </ModelVariables>
    <ModelStructure/>
</fmiModelDescription>
