<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="FeedbackController" guid="{97689a16-42c7-5b28-63bc-f1edfa8b0f58}" description="Real-time feedback on a single atom in cavity QED (Lynn, Birnbaum &amp; Kimble 2005, sections III-IV): RC low-pass, T -&gt; rho lookup, least-squares slope, a slower RC low-pass for the trigger, switching strategies; one sample per dt" generationTool="cavity-QED feedback FMUs (model-description 0.1.0)" variableNamingConvention="flat" numberOfEventIndicators="0">
  <CoSimulation modelIdentifier="FeedbackController" needsExecutionTool="false" canHandleVariableCommunicationStepSize="true" canInterpolateInputs="false" maxOutputDerivativeOrder="0" canRunAsynchronuously="false" canBeInstantiatedOnlyOncePerProcess="false" canNotUseMemoryManagementFunctions="true" canGetAndSetFMUstate="true" canSerializeFMUstate="true" providesDirectionalDerivative="false"/>
  <UnitDefinitions>
    <Unit name="s">
      <BaseUnit s="1"/>
    </Unit>
    <Unit name="m">
      <BaseUnit m="1"/>
    </Unit>
    <Unit name="m/s">
      <BaseUnit m="1" s="-1"/>
    </Unit>
    <Unit name="Hz">
      <BaseUnit s="-1"/>
    </Unit>
    <Unit name="rad/s">
      <BaseUnit s="-1" rad="1"/>
    </Unit>
  </UnitDefinitions>
  <TypeDefinitions>
    <SimpleType name="Level" description="Probe drive level (paper section IV)">
      <Enumeration>
        <Item name="exlo" value="0" description="Weak detection probe before the trigger"/>
        <Item name="lo" value="1" description="Shallow trapping level"/>
        <Item name="hi" value="2" description="Deep trapping level"/>
        <Item name="exhi" value="3" description="Extra-deep trapping level (2D, section IV.E)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="Strategy" description="Switching strategy (paper Table I)">
      <Enumeration>
        <Item name="constant" value="0" description="Hold constant_level after the trigger"/>
        <Item name="open_loop" value="1" description="Switch level_high &lt;-&gt; level_low every open_loop_period (O1-O4)"/>
        <Item name="naive" value="2" description="Asymmetric hysteresis on rho_dot_est (section IV.B)"/>
        <Item name="perfect_sensing" value="3" description="The same hysteresis on the box-filtered true rho_dot (section IV.A)"/>
        <Item name="wait_cycle" value="4" description="One forced switch, then wait (previous cycle - wait_offset) after each crossing (C1/C2, section IV.C)"/>
        <Item name="model_based" value="5" description="The same hysteresis on rho_dot from the model-based Kalman filter (issue 13)"/>
      </Enumeration>
    </SimpleType>
    <SimpleType name="DriveReference" description="What a drive level counts: photons in the empty cavity on resonance, or at the probe frequency">
      <Enumeration>
        <Item name="resonance" value="1" description="Photons in the empty cavity driven on resonance, n = (epsilon/kappa)^2"/>
        <Item name="probe" value="2" description="Photons in the empty cavity driven at the probe frequency, n (kappa^2/(kappa^2 + dcp^2)) with dcp = wc - wp (0.0321 n at the paper&apos;s parameters)"/>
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
    <ScalarVariable name="transmission" valueReference="1" description="Detected transmission T [photons]; noisy and legally negative, any finite value" causality="input" variability="continuous">
      <Real start="0"/>
    </ScalarVariable>
    <!-- 3 -->
    <ScalarVariable name="rho_true" valueReference="2" description="True distance rho from the cavity axis (diagnostics only)" causality="input" variability="continuous">
      <Real unit="m" start="0"/>
    </ScalarVariable>
    <!-- 4 -->
    <ScalarVariable name="rho_dot_true" valueReference="3" description="True radial velocity rho_dot (perfect-sensing strategy)" causality="input" variability="continuous">
      <Real unit="m/s" start="0"/>
    </ScalarVariable>
    <!-- 5 -->
    <ScalarVariable name="plant_drive_reference" valueReference="4" description="The plant&apos;s drive_reference_code (connect it so that a plant and a controller that count drive levels differently are an error at the first step; 0: not checked)" causality="input" variability="discrete">
      <Integer min="0" max="2" start="0"/>
    </ScalarVariable>
    <!-- 6 -->
    <ScalarVariable name="drive" valueReference="10" description="Drive in force for the next interval [photons, counted as drive_reference says]; n_exlo until the trigger" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 7 -->
    <ScalarVariable name="transmission_filtered" valueReference="11" description="RC low-pass filtered transmission T_f [photons]; 0 before the first step" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 8 -->
    <ScalarVariable name="rho_est" valueReference="12" description="rho_est: T_f through the outer-branch table of the level in force during the sample (rho_max of the table before the first step)" causality="output" variability="discrete" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 9 -->
    <ScalarVariable name="rho_dot_est" valueReference="13" description="rho_dot_est: least-squares slope of rho_est over the window (0 before two samples since the trigger)" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 10 -->
    <ScalarVariable name="transmission_trigger" valueReference="23" description="Trigger filter output T_trig [photons]: T through the RC low-pass at trigger_cutoff, compared with trigger_threshold at exlo; 0 before the first step" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 11 -->
    <ScalarVariable name="triggered" valueReference="14" description="The trigger has fired (T_trig exceeded trigger_threshold)" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- 12 -->
    <ScalarVariable name="trigger_time" valueReference="15" description="Time of the trigger sample; -1 before the trigger (read triggered)" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 13 -->
    <ScalarVariable name="level" valueReference="16" description="Drive level in force for the next interval" causality="output" variability="discrete" initial="calculated">
      <Enumeration declaredType="Level"/>
    </ScalarVariable>
    <!-- 14 -->
    <ScalarVariable name="switch_count" valueReference="17" description="Number of level changes so far, the trigger&apos;s exlo -&gt; high included" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- 15 -->
    <ScalarVariable name="clamped" valueReference="18" description="The last sample&apos;s lookup clamped T_f to the table&apos;s range" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- 16 -->
    <ScalarVariable name="clamp_count" valueReference="19" description="Number of clamped lookups so far" causality="output" variability="discrete" initial="calculated">
      <Integer/>
    </ScalarVariable>
    <!-- 17 -->
    <ScalarVariable name="window_ready" valueReference="20" description="The slope window holds slope_window/dt samples since the trigger" causality="output" variability="discrete" initial="calculated">
      <Boolean/>
    </ScalarVariable>
    <!-- 18 -->
    <ScalarVariable name="cycle_length" valueReference="21" description="Most recent wait-cycle cycle length; -1 before the first is measured" causality="output" variability="discrete" initial="calculated">
      <Real unit="s"/>
    </ScalarVariable>
    <!-- 19 -->
    <ScalarVariable name="rho_dot_true_filtered" valueReference="22" description="Box-filtered true rho_dot (the perfect-sensing signal)" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 20 -->
    <ScalarVariable name="rho_filter" valueReference="24" description="model_based: the filter&apos;s rho (Kalman or particle); 0 before the trigger and for other strategies" causality="output" variability="discrete" initial="calculated">
      <Real unit="m"/>
    </ScalarVariable>
    <!-- 21 -->
    <ScalarVariable name="rho_dot_filter" valueReference="25" description="model_based: the filter&apos;s rho_dot (Kalman or particle); 0 before the trigger and for other strategies" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 22 -->
    <ScalarVariable name="rho_dot_filter_sd" valueReference="26" description="model_based: the standard deviation of rho_dot the filter reports; 0 before the trigger" causality="output" variability="discrete" initial="calculated">
      <Real unit="m/s"/>
    </ScalarVariable>
    <!-- 23 -->
    <ScalarVariable name="angular_momentum_filter" valueReference="27" description="model_based: the filter&apos;s angular momentum per mass about the axis [m2/s]; 0 before the trigger" causality="output" variability="discrete" initial="calculated">
      <Real/>
    </ScalarVariable>
    <!-- 24 -->
    <ScalarVariable name="strategy" valueReference="30" description="Switching strategy (default wait_cycle: the paper&apos;s C1/C2)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Strategy" start="4"/>
    </ScalarVariable>
    <!-- 25 -->
    <ScalarVariable name="dt" valueReference="31" description="Sampling interval: one controller sample per dt; communication steps must be whole multiples of it" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="1e-6"/>
    </ScalarVariable>
    <!-- 26 -->
    <ScalarVariable name="lowpass_cutoff" valueReference="32" description="Cut-off of the RC low-pass on the transmission (paper: 100 kHz)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0" start="100000"/>
    </ScalarVariable>
    <!-- 27 -->
    <ScalarVariable name="slope_window" valueReference="33" description="Least-squares slope window, a whole number &gt;= 2 of dt (paper: 30-40 us)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="4e-5"/>
    </ScalarVariable>
    <!-- 28 -->
    <ScalarVariable name="trigger_threshold" valueReference="34" description="Trigger threshold on transmission_trigger [photons] (0.02: 7.4 sigma of its empty-cavity shot noise at detection efficiency 0.4, 5.6 at 0.3)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" start="0.02"/>
    </ScalarVariable>
    <!-- 29 -->
    <ScalarVariable name="trigger_cutoff" valueReference="48" description="Cut-off of the trigger&apos;s own RC low-pass on the transmission (10 kHz, tau = 16 us: a few times faster than an atom&apos;s transit of the mode centre, shot noise 0.18 of its per-sample value)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="Hz" min="0" start="10000"/>
    </ScalarVariable>
    <!-- 30 -->
    <ScalarVariable name="n_exlo" valueReference="35" description="Drive of exlo [photons in the empty cavity, on resonance or at the probe frequency as drive_reference says] (paper: 0.05)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" max="20" start="0.05"/>
    </ScalarVariable>
    <!-- 31 -->
    <ScalarVariable name="n_lo" valueReference="36" description="Drive of lo [photons] (paper: 0.15)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" max="20" start="0.15"/>
    </ScalarVariable>
    <!-- 32 -->
    <ScalarVariable name="n_hi" valueReference="37" description="Drive of hi [photons] (paper: 0.3)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" max="20" start="0.3"/>
    </ScalarVariable>
    <!-- 33 -->
    <ScalarVariable name="n_exhi" valueReference="38" description="Drive of exhi [photons] (paper 2D: 0.6)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" max="20" start="0.6"/>
    </ScalarVariable>
    <!-- 34 -->
    <ScalarVariable name="constant_level" valueReference="39" description="Level the constant strategy holds after the trigger (not exlo)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Level" start="2"/>
    </ScalarVariable>
    <!-- 35 -->
    <ScalarVariable name="level_high" valueReference="40" description="Deep level of a switching pair, put in force by the trigger (not exlo)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Level" start="2"/>
    </ScalarVariable>
    <!-- 36 -->
    <ScalarVariable name="level_low" valueReference="41" description="Shallow level of a switching pair (not exlo, not level_high)" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="Level" start="1"/>
    </ScalarVariable>
    <!-- 37 -->
    <ScalarVariable name="open_loop_period" valueReference="42" description="Open-loop switching interval (O1/O2: 45 us, O3/O4: 35 us)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="4.5e-5"/>
    </ScalarVariable>
    <!-- 38 -->
    <ScalarVariable name="lim" valueReference="43" description="Hysteresis limit lim: low -&gt; high when rho_dot rises through +lim" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" min="0" start="0.05"/>
    </ScalarVariable>
    <!-- 39 -->
    <ScalarVariable name="delta" valueReference="44" description="Hysteresis asymmetry: high -&gt; low when rho_dot falls through -(lim + delta)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m/s" min="0" start="0.03"/>
    </ScalarVariable>
    <!-- 40 -->
    <ScalarVariable name="box_filter" valueReference="45" description="Box filter on the true rho_dot for perfect sensing (paper: 10 us)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="1e-5"/>
    </ScalarVariable>
    <!-- 41 -->
    <ScalarVariable name="initial_switch_delay" valueReference="46" description="Delay of wait-cycle&apos;s one forced high -&gt; low switch after the trigger (45 us)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="4.5e-5"/>
    </ScalarVariable>
    <!-- 42 -->
    <ScalarVariable name="wait_offset" valueReference="47" description="Wait-cycle offset: a crossing schedules its switch (previous cycle - this) later" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="2e-5"/>
    </ScalarVariable>
    <!-- 43 -->
    <ScalarVariable name="detection_efficiency" valueReference="90" description="model_based: detection efficiency eta the filter assumes for the heterodyne noise of T (the plant&apos;s default 0.3)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" max="1" start="0.3"/>
    </ScalarVariable>
    <!-- 44 -->
    <ScalarVariable name="process_noise" valueReference="91" description="model_based: scale of the filter&apos;s process noise (1: the model&apos;s own momentum diffusion)" causality="parameter" variability="fixed" initial="exact">
      <Real min="0" start="1"/>
    </ScalarVariable>
    <!-- 45 -->
    <ScalarVariable name="estimator_lead" valueReference="92" description="model_based: the strategy acts on rho_dot + rho_ddot * lead from the filter (0: the present estimate)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="s" min="0" start="0"/>
    </ScalarVariable>
    <!-- 46 -->
    <ScalarVariable name="estimator_particles" valueReference="93" description="model_based: particles of the particle filter (cost per step proportional); 0 runs the extended Kalman filter" causality="parameter" variability="fixed" initial="exact">
      <Integer min="0" max="100000" start="256"/>
    </ScalarVariable>
    <!-- 47 -->
    <ScalarVariable name="g0" valueReference="50" description="Peak atom-field coupling g0 (half the single-photon Rabi frequency); paper: 2pi x 110 MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" min="0" start="691150383.7897545"/>
    </ScalarVariable>
    <!-- 48 -->
    <ScalarVariable name="kappa" valueReference="51" description="Cavity field decay rate kappa (energy decays at 2 kappa); paper: 2pi x 14.2 MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" min="0" start="89221231.36195011"/>
    </ScalarVariable>
    <!-- 49 -->
    <ScalarVariable name="gamma" valueReference="52" description="Atomic dipole decay rate gamma (population decays at 2 gamma); paper: 2pi x 2.6 MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" min="0" start="16336281.798666924"/>
    </ScalarVariable>
    <!-- 50 -->
    <ScalarVariable name="detuning_cavity" valueReference="53" description="Cavity detuning from the atom, wc - wa; paper: 2pi x (-47) MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="-295309709.4374405"/>
    </ScalarVariable>
    <!-- 51 -->
    <ScalarVariable name="detuning_probe" valueReference="54" description="Probe detuning from the atom, wp - wa; paper: 2pi x (-125) MHz" causality="parameter" variability="fixed" initial="exact">
      <Real unit="rad/s" start="-785398163.3974483"/>
    </ScalarVariable>
    <!-- 52 -->
    <ScalarVariable name="wavelength" valueReference="55" description="Wavelength lambda of the Cs D2 line (k = 2pi/lambda)" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="8.5235e-7"/>
    </ScalarVariable>
    <!-- 53 -->
    <ScalarVariable name="waist" valueReference="56" description="Cavity mode waist w0" causality="parameter" variability="fixed" initial="exact">
      <Real unit="m" min="0" start="1.4e-5"/>
    </ScalarVariable>
    <!-- 54 -->
    <ScalarVariable name="drive_reference" valueReference="59" description="What every drive level of this model counts: resonance, photons in the empty cavity on resonance (n = (epsilon/kappa)^2); probe, photons in the empty cavity at the probe frequency (n_probe = 0.0321 n at the paper&apos;s parameters). Give plant and controller the same value" causality="parameter" variability="fixed" initial="exact">
      <Enumeration declaredType="DriveReference" start="1"/>
    </ScalarVariable>
  </ModelVariables>
  <ModelStructure>
    <Outputs>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
    </Outputs>
    <InitialUnknowns>
      <Unknown index="6"/>
      <Unknown index="7"/>
      <Unknown index="8"/>
      <Unknown index="9"/>
      <Unknown index="10"/>
      <Unknown index="11"/>
      <Unknown index="12"/>
      <Unknown index="13"/>
      <Unknown index="14"/>
      <Unknown index="15"/>
      <Unknown index="16"/>
      <Unknown index="17"/>
      <Unknown index="18"/>
      <Unknown index="19"/>
      <Unknown index="20"/>
      <Unknown index="21"/>
      <Unknown index="22"/>
      <Unknown index="23"/>
    </InitialUnknowns>
  </ModelStructure>
</fmiModelDescription>
