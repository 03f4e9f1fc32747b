<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="AtomCavity" guid="{d6fee413-cd66-09be-6138-5c86746e96bd}" description="A single cesium atom in a high-finesse cavity (Lynn, Birnbaum, Kimble 2005): steady-state master equation at each position, mean dipole force, friction, momentum diffusion, gravity, atom drops and heterodyne shot noise" generationTool="cavity-QED feedback FMUs (model-description 0.1.0)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="AtomCavity" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="kg">
      <BaseUnit kg="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="K">
      <BaseUnit K="1"/>
    </Unit>
    <Unit name="m/s2">
      <BaseUnit m="1" s="-2"/>
    </Unit>
    <Unit name="N">
      <BaseUnit kg="1" m="1" s="-2"/>
    </Unit>
    <Unit name="J">
      <BaseUnit kg="1" m="2" s="-2"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="DriveReference" description="What a drive level counts: photons in the empty cavity on resonance, or at the probe frequency">
      <Enumeration>
        <Item name="resonance" value="1" description="Photons in the empty cavity driven on resonance, n = (epsilon/kappa)^2"/>
        <Item name="probe" value="2" description="Photons in the empty cavity driven at the probe frequency, n (kappa^2/(kappa^2 + dcp^2)) with dcp = wc - wp (0.0321 n at the paper&apos;s parameters)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Motion" description="Which degrees of freedom move">
      <Enumeration>
        <Item name="frozen" value="1" description="Atom held at its start position; forces, transmission and noise live"/>
        <Item name="two_d" value="2" description="x held at an antinode (x = 0, vx = 0): the paper&apos;s section IV.E"/>
        <Item name="three_d" value="3" description="Full three-dimensional motion"/>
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
    <ScalarVariable name="g0" valueReference="1" description="Peak atom-field coupling g0 (half the single-photon Rabi frequency); paper: 2pi x 110 MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" min="0" start="691150383.7897545"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="kappa" valueReference="2" description="Cavity field decay rate kappa (energy decays at 2 kappa); paper: 2pi x 14.2 MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" min="0" start="89221231.36195011"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="gamma" valueReference="3" description="Atomic dipole decay rate gamma (population decays at 2 gamma); paper: 2pi x 2.6 MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" min="0" start="16336281.798666924"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="detuning_cavity" valueReference="4" description="Cavity detuning from the atom, wc - wa; paper: 2pi x (-47) MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="-295309709.4374405"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="detuning_probe" valueReference="5" description="Probe detuning from the atom, wp - wa; paper: 2pi x (-125) MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="-785398163.3974483"/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="wavelength" valueReference="6" description="Wavelength lambda of the Cs D2 line (k = 2pi/lambda)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="8.5235e-7"/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="waist" valueReference="7" description="Cavity mode waist w0" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="1.4e-5"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="drive_reference" valueReference="59" description="What every drive level of this model counts: resonance, photons in the empty cavity on resonance (n = (epsilon/kappa)^2); probe, photons in the empty cavity at the probe frequency (n_probe = 0.0321 n at the paper&apos;s parameters). Give plant and controller the same value" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="DriveReference" start="1"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="mass" valueReference="8" description="Atomic mass m (133Cs: 132.905 u)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="kg" min="0" start="2.20693944646473e-25"/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="motion" valueReference="9" description="Which degrees of freedom move" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Motion" start="3"/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="seed" valueReference="10" description="Seed of the plant&apos;s one random stream (xoshiro256++ seeded by SplitMix64): drop, motion noise, shot noise" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" start="1"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="max_substep" valueReference="31" description="Longest dynamical step: each communication step of h is split into the fewest equal substeps of at most this (stochastic velocity Verlet; 5 ns gives 200 per us; the paper&apos;s Euler scheme used 3000 per us), so any host step gives the same physics" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="1e-12" max="1e-6" start="5e-9"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="shot_noise" valueReference="12" description="Add heterodyne shot noise to the detected transmission" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="detection_efficiency" valueReference="13" description="Overall detection efficiency eta (0.3: the exlo trigger is reliable and 27 % of drops trigger; the paper&apos;s 20 nm/sqrt(Hz) would be 0.0154, see cavity-qed detection)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" max="1" start="0.3"/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="drop" valueReference="14" description="Sample the start from the drop distribution (else use x0..vz0)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="x0" valueReference="15" description="Start position along the cavity axis (drop = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="y0" valueReference="16" description="Start height above the axis (drop = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="z0" valueReference="17" description="Start horizontal transverse position (drop = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="vx0" valueReference="18" description="Start velocity along the axis (drop = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="vy0" valueReference="19" description="Start vertical velocity (drop = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="vz0" valueReference="20" description="Start horizontal transverse velocity (drop = false)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="drop_mot_height" valueReference="21" description="Height of the MOT above the cavity axis (free fall from rest)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="0.0012"/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="drop_temperature" valueReference="22" description="Temperature of the released atoms (thermal velocity spread)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="K" min="0" start="1e-5"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="drop_start_height" valueReference="23" description="Height above the axis where a drop starts" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="2.8e-5"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="drop_aperture" valueReference="24" description="Full width in z of the aperture between the mirror substrates (z uniform over it)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="2e-5"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="escape_radius" valueReference="25" description="Distance from the axis beyond which an outward-moving atom is lost" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="3.08e-5"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="cavity_length" valueReference="26" description="Mirror separation L: the atom is lost at |x| &gt;= L/2" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="1.01e-5"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="gravity" valueReference="27" description="Gravitational acceleration along -y" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s2" min="0" start="9.81"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="table_intervals" valueReference="28" description="Grid intervals of the coefficient tables over g in [0, g0]" causality="parameter" variability="fixed" initial="exact">
      <Integer min="8" max="100000" start="300"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="dissipation" valueReference="29" description="Friction and momentum diffusion on (false: conservative motion in the mean force and gravity)" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="end_at_escape" valueReference="32" description="The atom&apos;s escape ends the run (fmi2Discard, fmi2Terminated true); false: the plant keeps stepping with the atom gone, escaped true and the outputs frozen, for hosts that do not handle fmi2Discard" causality="parameter" variability="fixed" initial="exact">
      <Boolean start="true"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="drive" valueReference="30" description="Drive: photons in the empty cavity, on resonance (n = (epsilon/kappa)^2) or at the probe frequency as drive_reference says; any value whose resonant n is in [0, 20] (at the probe frequency [0, 0.642] at the paper&apos;s parameters); coefficients interpolated between tabulated drives, exact at the paper&apos;s 0.05, 0.15, 0.3, 0.6 under either reading; held over each communication step: a drive that changes within a step is the host&apos;s to split into shorter steps" causality="input" variability="continuous">
      <Real min="0" max="20" start="0.05"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="transmission" valueReference="40" description="Detected transmission over the last step, photons (heterodyne, with shot noise when shot_noise)" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="transmission_ideal" valueReference="41" description="|&lt;a&gt;|^2 at the current position, photons" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="x" valueReference="42" description="Position along the cavity axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="y" valueReference="43" description="Vertical position (gravity along -y)" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="z" valueReference="44" description="Horizontal transverse position" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="rho" valueReference="45" description="Distance from the cavity axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="rho_dot" valueReference="46" description="Radial velocity d(rho)/dt" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="vx" valueReference="47" description="Velocity along the axis" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="vy" valueReference="48" description="Vertical velocity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="vz" valueReference="49" description="Horizontal transverse velocity" causality="output" variability="continuous" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="coupling" valueReference="50" description="Signed coupling g/g0 at the current position" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="excited" valueReference="51" description="Excited-state population &lt;s+s&gt;" causality="output" variability="continuous" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="force_x" valueReference="52" description="Mean dipole force, x" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="force_y" valueReference="53" description="Mean dipole force, y" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="force_z" valueReference="54" description="Mean dipole force, z" causality="output" variability="continuous" initial="calculated">
      <Real unit="N"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="kinetic_energy" valueReference="55" description="Kinetic energy m|v|^2/2" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="potential_energy" valueReference="56" description="Effective dipole potential U(g) for the drive in force (gravity excluded)" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="total_energy" valueReference="58" description="Total energy m|v|^2/2 + U(g) + m g_grav y (kinetic, dipole for the drive in force, gravity)" causality="output" variability="continuous" initial="calculated">
      <Real unit="J"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="escaped" valueReference="57" description="The atom has left the mode or hit a mirror (the run ends there unless end_at_escape is false)" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="drive_reference_code" valueReference="61" description="drive_reference as its Integer value (1 resonance, 2 probe), for the controller&apos;s plant_drive_reference: a controller that counts drive levels differently then refuses to step" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="fock_states" valueReference="60" description="Fock truncation N chosen by convergence for the start drive (between tabulated drives: the largest of the interpolation nodes)" causality="calculatedParameter" variability="fixed" initial="calculated">
      <Integer/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="34"/>
      <Unknown index="35"/>
      <Unknown index="36"/>
      <Unknown index="37"/>
      <Unknown index="38"/>
      <Unknown index="39"/>
      <Unknown index="40"/>
      <Unknown index="41"/>
      <Unknown index="42"/>
      <Unknown index="43"/>
      <Unknown index="44"/>
      <Unknown index="45"/>
      <Unknown index="46"/>
      <Unknown index="47"/>
      <Unknown index="48"/>
      <Unknown index="49"/>
      <Unknown index="50"/>
      <Unknown index="51"/>
      <Unknown index="52"/>
      <Unknown index="53"/>
      <Unknown index="54"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
