<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription
  fmiVersion="2.0"
  modelName="Drives.Motor"
  guid="{5f0a6c2e-0f4b-4d7e-9c3a-2b1d8e7f6a51}"
  description="A DC motor with a thermal port"
  generationTool="A tool of its own"
  generationDateAndTime="2026-01-01T00:00:00Z"
  variableNamingConvention="structured"
  numberOfEventIndicators="0">
  <ModelExchange modelIdentifier="Drives_Motor_me"/>
  <CoSimulation
    modelIdentifier="Drives_Motor"
    canHandleVariableCommunicationStepSize="true"
    canGetAndSetFMUstate="1">
    <SourceFiles>
      <File name="motor.c"/>
    </SourceFiles>
  </CoSimulation>
  <UnitDefinitions>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
      <DisplayUnit name="rev/min" factor="9.549296585513721"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
      <DisplayUnit name="degC" offset="-273.15"/>
    </Unit>
    <Unit name="degC">
      <BaseUnit K="1" offset="273.15"/>
    </Unit>
    <Unit name="N.m">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
    <Unit name="1"/>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Modelica.SIunits.AngularVelocity">
      <Real quantity="AngularVelocity" unit="rad/s" displayUnit="rev/min"/>
    </SimpleType>
    <SimpleType name="Modelica.SIunits.Temperature" description="absolute">
      <Real quantity="ThermodynamicTemperature" unit="K" displayUnit="degC" min="0.0" nominal="300"/>
    </SimpleType>
    <SimpleType name="Modelica.SIunits.TemperatureDifference">
      <Real quantity="ThermodynamicTemperature" unit="K" relativeQuantity="true"/>
    </SimpleType>
    <SimpleType name="Modelica.SIunits.Angle">
      <Real quantity="Angle" unit="rad" unbounded="true"/>
    </SimpleType>
    <SimpleType name="Gear">
      <Integer quantity="GearNumber" min="1" max="5"/>
    </SimpleType>
    <SimpleType name="Modelica.Blocks.Interfaces.BooleanInput">
      <Boolean/>
    </SimpleType>
    <SimpleType name="Label">
      <String/>
    </SimpleType>
    <SimpleType name="Modelica.Blocks.Types.Init">
      <Enumeration quantity="Initialisation">
        <Item name="NoInit" value="1" description="no initialisation"/>
        <Item name="SteadyState" value="2"/>
      </Enumeration>
    </SimpleType>
  </TypeDefinitions>
  <LogCategories>
    <Category name="logAll"/>
    <Category name="logStatusError" description="errors"/>
  </LogCategories>
  <DefaultExperiment startTime="0.0" stopTime="2.5" tolerance="1e-06" stepSize="0.001"/>
  <VendorAnnotations>
    <Tool name="Tool A">
      <Settings a="1"><Nested>text &amp; more</Nested><ScalarVariable name="not a variable"/></Settings>
    </Tool>
    <Tool name="Tool B"/>
  </VendorAnnotations>
  <ModelVariables>
    <!-- 1 -->
    <ScalarVariable name="w" valueReference="1" causality="output" variability="continuous" initial="calculated">
      <Real declaredType="Modelica.SIunits.AngularVelocity"/>
    </ScalarVariable>
    <!-- 2 -->
    <ScalarVariable name="T" valueReference="2" causality="output">
      <Real declaredType="Modelica.SIunits.Temperature" unit="degC" min="-273.15"/>
      <Annotations>
        <Tool name="Tool A"><Real name="ignored"/></Tool>
      </Annotations>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="dT" valueReference="3" causality="parameter" variability="fixed">
      <Real declaredType="Modelica.SIunits.TemperatureDifference" start="5" relativeQuantity="false"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="phi" valueReference="4" causality="local" initial="exact">
      <Real declaredType="Modelica.SIunits.Angle" start="0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="der(phi)" valueReference="1" causality="local">
      <Real declaredType="Modelica.SIunits.AngularVelocity" derivative="4"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="gear" valueReference="5" causality="parameter" variability="tunable">
      <Integer declaredType="Gear" start="2" max="4"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="on" valueReference="6" causality="input" variability="discrete">
      <Boolean declaredType="Modelica.Blocks.Interfaces.BooleanInput" start="true"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="label" valueReference="7" causality="parameter" variability="fixed">
      <String declaredType="Label" start="a &lt;motor&gt;"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="init" valueReference="8" causality="parameter" variability="fixed">
      <Enumeration declaredType="Modelica.Blocks.Types.Init" start="2"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="tau" valueReference="9" causality="input">
      <Real unit="N.m" start="0"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="1" dependencies="4 10" dependenciesKind="dependent dependent"/>
      <Unknown index="2" dependencies=""/>
    </Outputs>
    <Derivatives>
      <Unknown index="5" dependencies="10"/>
    </Derivatives>
    <InitialUnknowns>
      <Unknown index="1" dependencies="3 4" dependenciesKind="dependent fixed"/>
      <Unknown index="2"/>
      <Unknown index="5"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
