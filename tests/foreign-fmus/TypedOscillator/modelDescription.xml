<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="TypedOscillator"
  guid="{6a1c3b2e-0f4d-4c8e-9b1a-7d52e4f0c311}"
  description="Damped mass-spring oscillator that heats up by its damping"
  generationTool="Dymola Version 2023x (64-bit), 2022-10-07"
  generationDateAndTime="2024-03-14T09:26:53Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <CoSimulation
    modelIdentifier="TypedOscillator"
    canHandleVariableCommunicationStepSize="true"
    canInterpolateInputs="false"
    maxOutputDerivativeOrder="0"
    canNotUseMemoryManagementFunctions="false"
    canGetAndSetFMUstate="false"
    canSerializeFMUstate="false"
    providesDirectionalDerivative="false">
    <SourceFiles>
      <File
        name="TypedOscillator.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit
      name="degC">
      <BaseUnit
        K="1"
        offset="273.15"/>
      <DisplayUnit
        name="degF"
        factor="1.8"
        offset="32"/>
    </Unit>
    <Unit
      name="J/K">
      <BaseUnit
        kg="1"
        m="2"
        s="-2"
        K="-1"/>
    </Unit>
    <Unit
      name="K">
      <BaseUnit
        K="1"/>
      <DisplayUnit
        name="degC"
        offset="-273.15"/>
    </Unit>
    <Unit
      name="kg">
      <BaseUnit
        kg="1"/>
      <DisplayUnit
        name="g"
        factor="1000"/>
    </Unit>
    <Unit
      name="m">
      <BaseUnit
        m="1"/>
      <DisplayUnit
        name="mm"
        factor="1000"/>
    </Unit>
    <Unit
      name="m/s">
      <BaseUnit
        m="1"
        s="-1"/>
      <DisplayUnit
        name="km/h"
        factor="3.6"/>
    </Unit>
    <Unit
      name="m/s2">
      <BaseUnit
        m="1"
        s="-2"/>
    </Unit>
    <Unit
      name="N">
      <BaseUnit
        kg="1"
        m="1"
        s="-2"/>
    </Unit>
    <Unit
      name="N.s/m">
      <BaseUnit
        kg="1"
        s="-1"/>
    </Unit>
    <Unit
      name="N/m">
      <BaseUnit
        kg="1"
        s="-2"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType
      name="Modelica.Blocks.Interfaces.BooleanInput">
      <Boolean/>
    </SimpleType>
    <SimpleType
      name="Modelica.Blocks.Types.Init"
      description="Enumeration defining initialization of a block">
      <Enumeration>
        <Item name="NoInit"
          value="1"
          description="No initialization (start values are used as guess values with fixed=false)"/>
        <Item name="SteadyState"
          value="2"
          description="Steady state initialization (derivatives of states are zero)"/>
        <Item name="InitialState"
          value="3"
          description="Initialization with initial states"/>
        <Item name="InitialOutput"
          value="4"
          description="Initialization with initial outputs (and steady state of the states if possible)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType
      name="Modelica.SIunits.Acceleration">
      <Real
        quantity="Acceleration"
        unit="m/s2"/>
    </SimpleType>
    <SimpleType
      name="Modelica.SIunits.Force">
      <Real
        quantity="Force"
        unit="N"/>
    </SimpleType>
    <SimpleType
      name="Modelica.SIunits.HeatCapacity">
      <Real
        quantity="HeatCapacity"
        unit="J/K"
        min="0.0"/>
    </SimpleType>
    <SimpleType
      name="Modelica.SIunits.Mass">
      <Real
        quantity="Mass"
        unit="kg"
        min="0.0"
        max="1000.0"/>
    </SimpleType>
    <SimpleType
      name="Modelica.SIunits.Position">
      <Real
        quantity="Length"
        unit="m"
        displayUnit="mm"
        nominal="0.1"/>
    </SimpleType>
    <SimpleType
      name="Modelica.SIunits.Temperature">
      <Real
        quantity="ThermodynamicTemperature"
        unit="K"
        displayUnit="degC"
        relativeQuantity="false"
        min="0.0"
        nominal="300.0"/>
    </SimpleType>
    <SimpleType
      name="Modelica.SIunits.TranslationalDampingConstant">
      <Real
        quantity="TranslationalDampingConstant"
        unit="N.s/m"/>
    </SimpleType>
    <SimpleType
      name="Modelica.SIunits.TranslationalSpringConstant">
      <Real
        quantity="TranslationalSpringConstant"
        unit="N/m"/>
    </SimpleType>
    <SimpleType
      name="Modelica.SIunits.Velocity">
      <Real
        quantity="Velocity"
        unit="m/s"
        unbounded="false"/>
    </SimpleType>
    <SimpleType
      name="Modelica.Units.Name">
      <String/>
    </SimpleType>
    <SimpleType
      name="Substeps">
      <Integer
        quantity="Count"
        min="1"
        max="1000"/>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category
      name="logDynamicStateSelection"
      description="Log dynamic state selection"/>
    <Category
      name="logStatusWarning"
      description="Log messages with fmi2Warning status"/>
    <Category
      name="logStatusDiscard"
      description="Log messages with fmi2Discard status"/>
    <Category
      name="logStatusError"
      description="Log messages with fmi2Error status"/>
    <Category
      name="logStatusFatal"
      description="Log messages with fmi2Fatal status"/>
    <Category
      name="logStatusPending"
      description="Log messages with fmi2Pending status"/>
    <Category
      name="logAll"
      description="Log all messages"/>
    <Category
      name="logFmi2Call"
      description="Log all calls to fmi2 functions"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0"
    stopTime="2.0"/>
  <VendorAnnotations>
    <Tool
      name="Dymola">
      <Annotations>
        <Annotation
          name="Dymola.experimentSetupOutput">
          <Settings
            states="true"
            derivatives="true"
            inputs="true"
            outputs="true"
            auxiliaries="false">
            <Equidistant events="false" interval="0.001"/>
            <!-- a comment inside the tool's data -->
            <Note><![CDATA[x'' = (F - d x' - k x) / m  & <heat>]]></Note>
          </Settings>
        </Annotation>
        <Annotation
          name="Documentation">
          <info xmlns="http://www.w3.org/1999/xhtml"><p>A <b>damped</b> oscillator.</p></info>
        </Annotation>
      </Annotations>
    </Tool>
    <Tool
      name="org.example.provenance">
      <provenance xmlns="urn:example:provenance" revision="7">
        <step n="1" by="exporter">translated</step>
        <step n="2" by="packager"><deeper><deepest level="4"/></deeper></step>
      </provenance>
    </Tool>
  </VendorAnnotations>
  <ModelVariables>
    <!-- Index for next variable = 1 -->
    <ScalarVariable
      name="x"
      valueReference="33554432"
      description="Position of the mass"
      causality="output"
      variability="continuous"
      initial="exact">
      <Real
        declaredType="Modelica.SIunits.Position"
        start="0.1"/>
    </ScalarVariable>
    <!-- Index for next variable = 2 -->
    <ScalarVariable
      name="v"
      valueReference="33554433"
      description="Velocity of the mass"
      causality="output"
      variability="continuous"
      initial="exact">
      <Real
        declaredType="Modelica.SIunits.Velocity"
        start="0.0"/>
    </ScalarVariable>
    <!-- Index for next variable = 3 -->
    <ScalarVariable
      name="der(x)"
      valueReference="587202560"
      description="der(Position of the mass)">
      <Real
        declaredType="Modelica.SIunits.Velocity"
        derivative="1"/>
    </ScalarVariable>
    <!-- Index for next variable = 4 -->
    <ScalarVariable
      name="der(v)"
      valueReference="587202561"
      description="der(Velocity of the mass)">
      <Real
        declaredType="Modelica.SIunits.Acceleration"
        derivative="2"/>
    </ScalarVariable>
    <!-- Index for next variable = 5 -->
    <ScalarVariable
      name="T"
      valueReference="905969664"
      description="Temperature of the damper, in degC (overrides the type's K)"
      causality="output">
      <Real
        declaredType="Modelica.SIunits.Temperature"
        unit="degC"
        displayUnit="degF"/>
    </ScalarVariable>
    <!-- Index for next variable = 6 -->
    <ScalarVariable
      name="F"
      valueReference="352321536"
      description="External force"
      causality="input">
      <Real
        declaredType="Modelica.SIunits.Force"
        start="0.5"/>
    </ScalarVariable>
    <!-- Index for next variable = 7 -->
    <ScalarVariable
      name="damped"
      valueReference="436207616"
      description="Whether the damper acts"
      causality="input"
      variability="discrete">
      <Boolean
        declaredType="Modelica.Blocks.Interfaces.BooleanInput"
        start="true"/>
    </ScalarVariable>
    <!-- Index for next variable = 8 -->
    <ScalarVariable
      name="d"
      valueReference="16777216"
      description="Damping constant"
      causality="parameter"
      variability="fixed">
      <Real
        declaredType="Modelica.SIunits.TranslationalDampingConstant"
        start="0.4"/>
    </ScalarVariable>
    <!-- Index for next variable = 9 -->
    <ScalarVariable
      name="k"
      valueReference="16777217"
      description="Spring constant"
      causality="parameter"
      variability="fixed">
      <Real
        declaredType="Modelica.SIunits.TranslationalSpringConstant"
        start="10"/>
    </ScalarVariable>
    <!-- Index for next variable = 10 -->
    <ScalarVariable
      name="m"
      valueReference="16777218"
      description="Mass (min and max from its type)"
      causality="parameter"
      variability="fixed">
      <Real
        declaredType="Modelica.SIunits.Mass"
        start="0.5"/>
    </ScalarVariable>
    <!-- Index for next variable = 11 -->
    <ScalarVariable
      name="C"
      valueReference="16777219"
      description="Heat capacity of the damper"
      causality="parameter"
      variability="fixed">
      <Real
        declaredType="Modelica.SIunits.HeatCapacity"
        start="2"/>
    </ScalarVariable>
    <!-- Index for next variable = 12 -->
    <ScalarVariable
      name="T_start"
      valueReference="16777220"
      description="Initial temperature of the damper"
      causality="parameter"
      variability="fixed">
      <Real
        declaredType="Modelica.SIunits.Temperature"
        start="293.15"/>
    </ScalarVariable>
    <!-- Index for next variable = 13 -->
    <ScalarVariable
      name="substeps"
      valueReference="16777221"
      description="RK4 substeps per communication step"
      causality="parameter"
      variability="fixed">
      <Integer
        declaredType="Substeps"
        start="10"/>
    </ScalarVariable>
    <!-- Index for next variable = 14 -->
    <ScalarVariable
      name="init"
      valueReference="16777222"
      description="Type of initialization"
      causality="parameter"
      variability="fixed">
      <Enumeration
        declaredType="Modelica.Blocks.Types.Init"
        start="3"/>
    </ScalarVariable>
    <!-- Index for next variable = 15 -->
    <ScalarVariable
      name="label"
      valueReference="16777223"
      description="Name of the spring"
      causality="parameter"
      variability="fixed">
      <String
        declaredType="Modelica.Units.Name"
        start="spring 1"/>
    </ScalarVariable>
    <!-- Index for next variable = 16 -->
    <ScalarVariable
      name="setupTolerance"
      valueReference="100663296"
      description="The tolerance fmi2SetupExperiment received (0 if it defined none)"
      variability="fixed"
      initial="calculated">
      <Real/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1"
        dependencies=""
        dependenciesKind=""/>
      <Unknown index="2"
        dependencies=""
        dependenciesKind=""/>
      <Unknown index="5"
        dependencies=""
        dependenciesKind=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="3"
        dependencies="2"
        dependenciesKind="constant"/>
      <Unknown index="4"
        dependencies="1 2 6 7"
        dependenciesKind="fixed fixed fixed dependent"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="3"
        dependencies="2"
        dependenciesKind="dependent"/>
      <Unknown index="4"
        dependencies="1 2 6 7 8 9 10"
        dependenciesKind="dependent dependent dependent dependent dependent dependent dependent"/>
      <Unknown index="5"
        dependencies="12"
        dependenciesKind="dependent"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
