"""fmpy against AtomCavity.fmu, the atom-cavity plant.

What an importer sees: a valid archive; simulate_fmu at a 1 us output interval in every
motion mode; an escape ends the run cleanly (fmi2Discard + fmi2Terminated); frozen mode
reproduces the physics core's numbers (checked against the `cavity-qed coefficients`
CLI, i.e. direct steady-state solves); the same seed gives bit-identical outputs across
runs, threads and FMU-state restores; misuse is an error with a message, never a crash.
"""

import concurrent.futures

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import fmi2LastSuccessfulTime, fmi2Terminated  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from fmi_helpers import Instance, stepped  # noqa: E402
from project_helpers import coefficient_rows  # noqa: E402

H = 1e-6
HBAR = 1.054571817e-34
MOTION = {"frozen": 1, "two_d": 2, "three_d": 3}
OUTPUTS = ["transmission", "transmission_ideal", "x", "y", "z", "rho", "rho_dot", "escaped"]


@pytest.fixture(scope="module")
def fmu(plant_fmu):
    """The FMU of conftest's md, unzipdir and vr."""
    return plant_fmu


def test_validate_reports_no_problems(plant_fmu):
    assert validate_fmu(plant_fmu) == []


def test_variables_the_issue_names_exist_with_units(md):
    names = {v.name: v for v in md.modelVariables}
    for n in ["drive", "transmission", "transmission_ideal", "x", "y", "z", "rho", "rho_dot", "vx", "vy",
              "vz", "coupling", "excited", "force_x", "force_y", "force_z", "kinetic_energy",
              "potential_energy", "escaped", "motion", "seed", "max_substep", "shot_noise",
              "detection_efficiency", "drop", "x0", "y0", "z0", "vx0", "vy0", "vz0", "escape_radius",
              "g0", "kappa", "gamma", "detuning_cavity", "detuning_probe", "wavelength", "waist", "mass"]:
        assert n in names, n
    assert names["drive"].causality == "input"
    assert names["force_x"].unit == "N" and names["x"].unit == "m" and names["kappa"].unit == "rad/s"
    assert md.defaultExperiment.stepSize == "1e-06" or float(md.defaultExperiment.stepSize) == 1e-6


@pytest.mark.parametrize("motion", sorted(MOTION))
def test_simulate_fmu_runs_in_every_motion_mode(plant_fmu, motion):
    result = simulate_fmu(
        plant_fmu, stop_time=2e-4, output_interval=H, output=OUTPUTS,
        start_values={"motion": MOTION[motion], "drive": 0.3, "drop": False, "y0": 2e-6, "seed": 5},
    )
    assert len(result) > 10
    assert np.all(np.isfinite(result["rho"]))
    if motion == "frozen":
        assert np.all(result["rho"] == 2e-6) and len(result) == 201
    if motion == "two_d":
        assert np.all(result["x"] == 0.0)
    # Shot noise: the detected transmission scatters around the ideal one.
    assert np.std(result["transmission"] - result["transmission_ideal"]) > 0


def test_an_escape_ends_simulate_fmu_cleanly(plant_fmu):
    # A drop at the weak exlo drive is not trapped: it falls through the mode and leaves.
    result = simulate_fmu(plant_fmu, stop_time=2e-3, output_interval=H, output=OUTPUTS,
                          start_values={"drive": 0.05, "seed": 2})
    assert result["time"][-1] < 2e-3 - H
    assert result["escaped"][-1] and not result["escaped"][0]


def test_escape_through_the_low_level_api(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        f.setDebugLogging(True, ["logEvents"])
        f.setReal([vr["drive"]], [0.05])
        inst.init()
        t, running = 0.0, True
        for _ in range(5000):
            running = stepped(f, t, H)
            if not running:
                break
            t += H
        assert not running
        last = f.getRealStatus(fmi2LastSuccessfulTime)
        assert f.getBooleanStatus(fmi2Terminated) and t <= last <= t + H
        assert f.getBoolean([vr["escaped"]]) == [True]
        assert "the atom escaped" in inst.messages()


def test_with_end_at_escape_false_the_plant_keeps_stepping_with_its_outputs_frozen(plant_fmu):
    """For hosts that ignore fmi2Discard: the same drop as the default run, then fmi2OK
    steps with `escaped` true and every output as it was at the escape."""
    args = dict(stop_time=2e-3, output_interval=H, output=OUTPUTS)
    start = {"drive": 0.05, "seed": 2}
    ended = simulate_fmu(plant_fmu, start_values=start, **args)
    kept = simulate_fmu(plant_fmu, start_values={**start, "end_at_escape": False}, **args)
    assert kept["time"][-1] == pytest.approx(2e-3) and ended["time"][-1] < 1e-3
    n = len(ended)
    assert kept[:n - 1].tobytes() == ended[:n - 1].tobytes()
    # fmpy records the step that ended the run at fmi2LastSuccessfulTime, the escape
    # itself; kept, the same step ends at its communication point, with the same outputs.
    assert ended["time"][n - 1] <= kept["time"][n - 1]
    assert [kept[o][n - 1] for o in OUTPUTS] == [ended[o][n - 1] for o in OUTPUTS]
    assert kept["escaped"][n - 1] and np.all(kept["escaped"][n - 1:])
    for name in OUTPUTS:
        assert np.all(kept[name][n - 1:] == kept[name][n - 1]), name


def cli_row(drive, g_over_g0):
    """The `cavity-qed coefficients` row at one drive and g/g0 (a direct steady-state solve)."""
    return coefficient_rows(drive, [g_over_g0])[0]


def frozen_at(inst, vr, x, y, z, drive):
    """The atom held at (x, y, z) (frozen motion, no drop, no shot noise) at `drive`,
    initialised."""
    f = inst.fmu
    f.setInteger([vr["motion"]], [MOTION["frozen"]])
    f.setBoolean([vr["drop"], vr["shot_noise"]], [False, False])
    f.setReal([vr["x0"], vr["y0"], vr["z0"], vr["drive"]], [x, y, z, drive])
    inst.init()


def test_frozen_mode_reproduces_the_physics_core(md, unzipdir, vr):
    k = 2 * np.pi / 852.35e-9
    w0 = 14e-6
    for x, y, z in [(0.0, 3e-6, 0.0), (40e-9, 5e-6, -2e-6), (-60e-9, 1e-6, 7e-6)]:
        with Instance(md, unzipdir) as inst:
            f = inst.fmu
            frozen_at(inst, vr, x, y, z, 0.3)
            for i in range(3):
                f.doStep(i * H, H)
            names = ["transmission_ideal", "transmission", "coupling", "force_x", "force_y", "force_z", "rho"]
            got = dict(zip(names, f.getReal([vr[n] for n in names])))
        gauss = np.exp(-(y * y + z * z) / w0**2)
        g_over_g0 = np.cos(k * x) * gauss
        assert got["coupling"] == pytest.approx(g_over_g0, rel=1e-12)
        row = cli_row(0.3, float(abs(g_over_g0)))
        assert got["transmission_ideal"] == pytest.approx(row["abs_a_sq"], rel=1e-6)
        assert got["transmission"] == pytest.approx(row["abs_a_sq"], rel=1e-6)
        g0 = 2 * np.pi * 110e6
        grad = np.array([-k * g0 * np.sin(k * x) * gauss, -2 * y / w0**2 * g0 * g_over_g0,
                         -2 * z / w0**2 * g0 * g_over_g0])
        force = -HBAR * grad * np.sign(g_over_g0) * row["x_mean"]  # <X> is odd in g
        for i, axis in enumerate("xyz"):
            assert got[f"force_{axis}"] == pytest.approx(force[i], rel=1e-6, abs=1e-6 * np.abs(force).max())


@pytest.mark.parametrize("drives", [(0.2, 0.77), (2.3, 0.013), (4.9, 0.3)])
def test_the_drive_is_a_continuous_input(md, unzipdir, vr, drives):
    """Drives between the coefficient surface's nodes, set as the input after
    initialisation (the second one mid-run), against the CLI's exact solve at that drive."""
    x, y, z = 40e-9, 5e-6, -2e-6
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        frozen_at(inst, vr, x, y, z, 0.05)
        names = ["transmission_ideal", "coupling", "force_x", "excited"]
        for i, drive in enumerate(drives):
            f.setReal([vr["drive"]], [drive])
            f.doStep(i * H, H)
            got = dict(zip(names, f.getReal([vr[n] for n in names])))
            row = cli_row(drive, float(abs(got["coupling"])))
            assert got["transmission_ideal"] == pytest.approx(row["abs_a_sq"], rel=1e-6)
            assert got["excited"] == pytest.approx(row["excited"], rel=1e-6)
            g0 = 2 * np.pi * 110e6
            k = 2 * np.pi / 852.35e-9
            gauss = np.exp(-(y * y + z * z) / 14e-6**2)
            force_x = HBAR * k * g0 * np.sin(k * x) * gauss * np.sign(got["coupling"]) * row["x_mean"]
            assert got["force_x"] == pytest.approx(force_x, rel=1e-6)


def run_record(md, unzipdir, vr, seed, steps=300, name="inst"):
    with Instance(md, unzipdir, name=name) as inst:
        f = inst.fmu
        f.setInteger([vr["seed"]], [seed])
        f.setReal([vr["drive"]], [0.3])
        inst.init()
        rows = []
        for i in range(steps):
            if not stepped(f, i * H, H):
                break
            rows.append(tuple(f.getReal([vr[n] for n in ["transmission", "x", "y", "z", "vy"]])))
        return rows


def test_the_same_seed_is_bit_identical_across_runs_and_threads(md, unzipdir, vr):
    reference = {s: run_record(md, unzipdir, vr, s) for s in (3, 4)}
    assert reference[3] != reference[4]
    assert run_record(md, unzipdir, vr, 3) == reference[3]
    with concurrent.futures.ThreadPoolExecutor(max_workers=4) as pool:
        seeds = [3, 4] * 4
        results = list(pool.map(lambda s: run_record(md, unzipdir, vr, s, name=f"t{s}"), seeds))
    for s, rows in zip(seeds, results):
        assert rows == reference[s]


def test_fmu_state_restore_and_serialization_reproduce_the_run(md, unzipdir, vr):
    names = ["transmission", "x", "y", "z", "vx", "vy", "vz"]

    def continue_run(f):
        """Steps 20..60 with a drive switching between hi and lo; returns the outputs."""
        rows = []
        for i in range(20, 60):
            f.setReal([vr["drive"]], [0.3 if i % 10 < 5 else 0.15])
            f.doStep(i * H, H)
            rows.append(f.getReal([vr[n] for n in names]))
        return rows

    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        f.setInteger([vr["motion"], vr["seed"]], [MOTION["three_d"], 9])
        f.setBoolean([vr["drop"]], [False])
        f.setReal([vr["y0"], vr["vz0"], vr["drive"]], [2e-6, 0.03, 0.3])
        inst.init()
        for i in range(20):
            f.doStep(i * H, H)
        state = f.getFMUstate()
        first = continue_run(f)
        f.setFMUstate(state)
        assert continue_run(f) == first
        blob = f.serializeFMUstate(state)
        f.freeFMUstate(state)
    # A fresh instance continues bit-identically from the serialised state.
    with Instance(md, unzipdir, name="other") as inst:
        f = inst.fmu
        s = f.deSerializeFMUstate(blob)
        f.setFMUstate(s)
        assert continue_run(f) == first
        f.freeFMUstate(s)


INITIAL = ["transmission", "transmission_ideal", "x", "y", "z", "rho", "rho_dot", "vx", "vy",
           "vz", "coupling", "excited", "kinetic_energy", "potential_energy", "total_energy"]


def test_outputs_read_in_initialization_mode_are_what_the_first_step_sees(md, unzipdir, vr):
    """FMI 2.0 lets a host read `initial="calculated"` outputs in Initialization Mode (as
    libcosim and Ecos do for every connected output); they are the plant that
    fmi2ExitInitializationMode makes from what is set by then, bit for bit."""
    refs = [vr[n] for n in INITIAL]

    def run(read_in_init):
        with Instance(md, unzipdir) as inst:
            f = inst.fmu
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            f.setInteger([vr["seed"]], [11])
            early = None
            if read_in_init:
                first = f.getReal(refs)
                # A parameter set after a read moves what the next read sees: another
                # seed draws another start.
                f.setInteger([vr["seed"]], [12])
                early = (f.getReal(refs), f.getInteger([vr["fock_states"]]),
                         f.getBoolean([vr["escaped"]]))
                assert first[refs.index(vr["x"])] != early[0][refs.index(vr["x"])]
            else:
                f.setInteger([vr["seed"]], [12])
            f.exitInitializationMode()
            after = (f.getReal(refs), f.getInteger([vr["fock_states"]]),
                     f.getBoolean([vr["escaped"]]))
            rows = [after[0]]
            for k in range(50):
                assert stepped(f, k * H, H)
                rows.append(f.getReal(refs))
            return early, after, rows

    early, after, rows = run(read_in_init=True)
    assert early == after
    assert not after[2][0] and after[1][0] > 0
    # Reading in Initialization Mode changes nothing that follows.
    assert run(read_in_init=False)[2] == rows


def test_misuse_is_an_error_not_a_crash(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        with pytest.raises(FMICallException):
            f.setReal([9999], [1.0])
        assert "9999" in inst.last()
        with pytest.raises(FMICallException):
            f.setReal([vr["drive"]], [float("nan")])
        assert "drive" in inst.last()
        with pytest.raises(FMICallException):
            f.setReal([vr["drive"]], [-1.0])
        assert "drive" in inst.last()
        inst.init()
        with pytest.raises(FMICallException):
            f.setReal([vr["kappa"]], [1e8])
        assert "kappa" in inst.last()
        with pytest.raises(FMICallException):
            f.setReal([vr["rho"]], [1.0])
        f.doStep(0.0, H)
        with pytest.raises(FMICallException):
            f.doStep(5 * H, H)  # not the current time
    # A parameter combination the plant rejects names the parameter at initialization.
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        f.setReal([vr["drop_mot_height"]], [1e-6])
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        with pytest.raises(FMICallException):
            f.exitInitializationMode()
        assert "drop_mot_height" in inst.messages()
    # An unknown motion enumeration value is rejected when set.
    with Instance(md, unzipdir) as inst:
        with pytest.raises(FMICallException):
            inst.fmu.setInteger([vr["motion"]], [7])
        assert "motion" in inst.last()
