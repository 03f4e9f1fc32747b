"""fmpy against FeedbackController.fmu (the feedback controller of Lynn, Birnbaum & Kimble
2005, sections III-IV), built by `cargo xtask fmu`.

What an independent importer sees: a valid archive; the estimators through the FMI
interface, one 1 us step at a time, agree with scipy.signal.lfilter and numpy.polyfit (the
trigger's own low-pass too, and the trigger fires at the first sample its lfilter output
exceeds trigger_threshold);
open loop switches exactly every open_loop_period after the trigger (low-level API and
simulate_fmu); misuse is an error, never a crash; FMU states reproduce the run exactly.
"""

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    fmi2Error,
)
from fmpy.validation import validate_fmu  # noqa: E402

import fmi_helpers  # noqa: E402
from project_helpers import check_lfilter, rc, slope_tolerance, window_slopes  # noqa: E402

DT = 1e-6
# Enumeration values (modelDescription TypeDefinitions Level / Strategy).
EXLO, LO, HI, EXHI = 0, 1, 2, 3
CONSTANT, OPEN_LOOP, NAIVE, PERFECT_SENSING, WAIT_CYCLE = 0, 1, 2, 3, 4


@pytest.fixture(scope="module")
def fmu(controller_fmu):
    """The FMU of conftest's md, unzipdir and vr."""
    return controller_fmu


class Instance(fmi_helpers.Instance):
    """The shared recording instance, named "ctrl" by default."""

    def __init__(self, md, unzipdir, name="ctrl"):
        super().__init__(md, unzipdir, name=name)


REAL_OUTPUTS = ["drive", "transmission_filtered", "transmission_trigger", "rho_est", "rho_dot_est",
                "trigger_time", "cycle_length"]
INT_OUTPUTS = ["level", "switch_count", "clamp_count"]
BOOL_OUTPUTS = ["triggered", "window_ready", "clamped"]


def run(inst, vr, transmission, k_from=0):
    """One 1 us step per sample of `transmission`; returns every output per step."""
    f = inst.fmu
    real_vrs = [vr[n] for n in REAL_OUTPUTS]
    int_vrs = [vr[n] for n in INT_OUTPUTS]
    bool_vrs = [vr[n] for n in BOOL_OUTPUTS]
    t_vr = [vr["transmission"]]
    rows = {n: [] for n in REAL_OUTPUTS + INT_OUTPUTS + BOOL_OUTPUTS}
    for i, x in enumerate(transmission):
        f.setReal(t_vr, [float(x)])
        f.doStep(currentCommunicationPoint=(k_from + i) * DT, communicationStepSize=DT)
        for n, v in zip(REAL_OUTPUTS, f.getReal(real_vrs)):
            rows[n].append(v)
        for n, v in zip(INT_OUTPUTS, f.getInteger(int_vrs)):
            rows[n].append(v)
        for n, v in zip(BOOL_OUTPUTS, f.getBoolean(bool_vrs)):
            rows[n].append(bool(v))
    return {n: np.array(v) for n, v in rows.items()}


def test_validate_reports_no_problems(controller_fmu):
    assert validate_fmu(controller_fmu) == []


def test_model_description_as_fmpy_reads_it(md):
    by_name = {v.name: v for v in md.modelVariables}
    for name in ["transmission", "rho_true", "rho_dot_true"]:
        assert by_name[name].causality == "input"
    outputs = {u.variable.name for u in md.outputs}
    assert {"drive", "transmission_filtered", "rho_est", "rho_dot_est", "triggered", "trigger_time",
            "level", "switch_count"} <= outputs
    assert by_name["strategy"].declaredType.name == "Strategy"
    assert by_name["strategy"].start == str(WAIT_CYCLE)
    assert [i.name for i in by_name["level"].declaredType.items] == ["exlo", "lo", "hi", "exhi"]
    assert by_name["rho_est"].unit == "m" and by_name["rho_dot_est"].unit == "m/s"
    assert by_name["lowpass_cutoff"].unit == "Hz" and by_name["slope_window"].unit == "s"
    assert by_name["trigger_cutoff"].unit == "Hz"
    assert by_name["transmission_trigger"].causality == "output"
    for name, start in [("dt", 1e-6), ("lowpass_cutoff", 100e3), ("slope_window", 40e-6),
                        ("trigger_cutoff", 10e3), ("trigger_threshold", 0.02),
                        ("n_exlo", 0.05), ("n_lo", 0.15), ("n_hi", 0.3), ("n_exhi", 0.6),
                        ("open_loop_period", 45e-6), ("lim", 0.05), ("delta", 0.03),
                        ("box_filter", 10e-6), ("initial_switch_delay", 45e-6), ("wait_offset", 20e-6),
                        ("waist", 14e-6)]:
        assert float(by_name[name].start) == start, name
    for name in ["g0", "kappa", "gamma", "detuning_cavity", "detuning_probe"]:
        assert by_name[name].unit == "rad/s"


@pytest.fixture(scope="module")
def random_run(md, unzipdir, vr):
    """25 000 samples of seeded random transmission: quiet (never above the threshold) for
    3 000 samples, then noisy about 0.03 photons, spanning the 0.02 threshold and often
    negative. Default strategy (wait_cycle)."""
    rng = np.random.default_rng(20050815)
    quiet = rng.normal(0.0, 0.004, 3000)
    loud = 0.03 + 0.02 * rng.standard_normal(22000)
    T = np.concatenate([quiet, loud])
    assert (T < 0).mean() > 0.05 and T.max() > 0.02
    with Instance(md, unzipdir) as inst:
        inst.init()
        out = run(inst, vr, T)
        fc = inst.fmu.getReal([vr["lowpass_cutoff"]])[0]
        fc_trig = inst.fmu.getReal([vr["trigger_cutoff"]])[0]
        threshold = inst.fmu.getReal([vr["trigger_threshold"]])[0]
        window = inst.fmu.getReal([vr["slope_window"]])[0]
    out["T"] = T
    out["fc"] = fc
    out["fc_trig"] = fc_trig
    out["threshold"] = threshold
    out["n"] = int(round(window / DT))
    return out


def test_lowpass_is_lfilter_at_rest(random_run):
    check_lfilter(random_run["transmission_filtered"], rc(random_run["fc"], DT, random_run["T"]))


def test_trigger_lowpass_is_lfilter_at_rest_and_decides_the_trigger(random_run):
    # The trigger's own filter (trigger_cutoff, 10 kHz), from rest, on every sample (it
    # keeps running after the trigger); the trigger is its first sample above the threshold.
    want = rc(random_run["fc_trig"], DT, random_run["T"])
    check_lfilter(random_run["transmission_trigger"], want)
    above = want > random_run["threshold"]
    k0 = int(np.argmax(above))
    assert above[k0] and k0 > 3000
    assert int(np.argmax(random_run["triggered"])) == k0
    # The 100 kHz estimator filter crossed the threshold earlier: the trigger does not use it.
    assert int(np.argmax(rc(random_run["fc"], DT, random_run["T"]) > random_run["threshold"])) < k0


def test_slope_is_polyfit_of_rho_est_over_the_window(random_run):
    n = random_run["n"]
    y, got = random_run["rho_est"], random_run["rho_dot_est"]
    triggered = random_run["triggered"]
    k0 = int(np.argmax(triggered))
    assert triggered[k0] and 3000 <= k0 < 3100, k0
    assert not triggered[:k0].any() and triggered[k0:].all()
    assert np.all(got[: k0 + 1] == 0.0), "no slope before two samples since the trigger"
    assert np.all(random_run["trigger_time"][:k0] == -1.0)
    # Sample k is taken at the end of its step, (k + 1) dt.
    assert random_run["trigger_time"][k0] == pytest.approx((k0 + 1) * DT, rel=1e-12)
    # 1e-12 relative plus 1e-14 of numpy.polyfit's own rounding floor (see
    # project_helpers.polyfit_floor).
    def close(have, want, windows_max):
        return np.abs(have - want) <= slope_tolerance(want, windows_max, n, DT)

    # Filling window: the samples since the trigger.
    for k in range(k0 + 1, k0 + n - 1):
        m = k - k0 + 1
        w = y[k - m + 1 : k + 1]
        want = np.polyfit(DT * np.arange(m), w, 1)[0]
        assert close(got[k], want, np.abs(w).max()), (k, got[k], want)
        assert not random_run["window_ready"][k]
    # Full window, all at once.
    windows, want = window_slopes(y, k0, n, DT)
    have = got[k0 + n - 1 :]
    assert len(have) > 20_000
    assert random_run["window_ready"][k0 + n - 1 :].all()
    ok = close(have, want, np.abs(windows).max(axis=1))
    assert ok.all(), np.flatnonzero(~ok)[:10]
    typical = np.abs(want) > 1e-2 * np.sqrt(np.mean(want**2))
    assert typical.mean() > 0.9
    assert np.max(np.abs(have[typical] / want[typical] - 1)) <= 1e-12


def test_random_run_switches_and_clamps(random_run):
    # wait_cycle: the forced switch 45 us after the trigger, level changes counted.
    k0 = int(np.argmax(random_run["triggered"]))
    level = random_run["level"]
    assert np.all(level[:k0] == EXLO) and level[k0] == HI
    assert level[k0 + 44] == HI and level[k0 + 45] == LO
    sc = random_run["switch_count"]
    assert sc[-1] == 1 + np.count_nonzero(np.diff(level[k0:]) != 0)
    drive = random_run["drive"]
    assert set(np.unique(drive)) <= {0.05, 0.15, 0.3}
    # Negative filtered transmission clamps to rho_max (3 w0 = 42 um).
    neg = random_run["transmission_filtered"] < 0
    assert neg.any()
    assert np.all(random_run["clamped"][neg])
    assert np.all(random_run["rho_est"][neg] == pytest.approx(42e-6, rel=1e-12))
    assert random_run["clamp_count"][-1] == random_run["clamped"].sum()


def trigger_input(n_quiet=100, n=700, level=0.05):
    T = np.zeros(n)
    T[n_quiet:] = level
    return T


def check_open_loop(level, drive, k0, period, n_lo, n_hi):
    """Level after sample k: hi on even periods since the trigger sample k0, lo on odd."""
    k = np.arange(k0, len(level))
    want = np.where(((k - k0) // period) % 2 == 0, HI, LO)
    assert np.array_equal(level[k0:], want)
    assert np.array_equal(drive[k0:], np.where(want == HI, n_hi, n_lo))
    switches = k0 + np.flatnonzero(np.diff(level[k0:]) != 0) + 1
    assert np.array_equal(switches, k0 + period * np.arange(1, len(switches) + 1))
    assert len(switches) >= 10


def test_open_loop_switches_exactly_every_period(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        inst.fmu.setInteger([vr["strategy"]], [OPEN_LOOP])
        inst.init()
        out = run(inst, vr, trigger_input(n=800))
    k0 = int(np.argmax(out["triggered"]))
    # The step to 0.05 at k = 100 through the 10 kHz trigger filter from rest crosses 0.02
    # after tau ln(0.05/0.03) = 8.1 us: on the 9th sample of the step.
    assert k0 == int(np.argmax(rc(10e3, DT, trigger_input(n=800)) > 0.02)) == 108
    assert np.all(out["level"][:k0] == EXLO) and np.all(out["drive"][:k0] == 0.05)
    check_open_loop(out["level"], out["drive"], k0, 45, 0.15, 0.3)


def test_open_loop_through_simulate_fmu(controller_fmu):
    # A ramp: simulate_fmu interpolates inputs linearly and would split a communication
    # step at a discontinuity (an input event), which a 1 us controller rejects.
    signal = np.array(
        [(0.0, 0.0, 20e-6, 0.0), (1e-3, 0.1, 20e-6, 0.0)],
        dtype=[("time", np.float64), ("transmission", np.float64), ("rho_true", np.float64),
               ("rho_dot_true", np.float64)],
    )
    result = simulate_fmu(
        controller_fmu,
        stop_time=1e-3,
        output_interval=DT,
        input=signal,
        start_values={"strategy": OPEN_LOOP, "open_loop_period": 35e-6},
        output=["drive", "level", "triggered", "trigger_time"],
    )
    assert len(result) == 1001
    np.testing.assert_allclose(np.diff(result["time"]), DT, rtol=1e-9)
    # Row i + 1 holds the outputs of the sample taken over the step from row i's time to
    # its own: the sample of time (i + 1) dt, the end of its step.
    level, drive = result["level"][1:], result["drive"][1:]
    k0 = int(np.argmax(result["triggered"][1:]))
    assert result["trigger_time"][k0 + 1] == pytest.approx((k0 + 1) * DT, rel=1e-12)
    assert result["trigger_time"][k0] == -1.0
    check_open_loop(level, drive, k0, 35, 0.15, 0.3)


def test_setup_logs_the_branch_inverted(md, unzipdir):
    with Instance(md, unzipdir) as inst:
        inst.fmu.setDebugLogging(True, ["logEvents"])
        inst.init()
        events = [m for _, c, m in inst.log if c == "logEvents"]
    text = "\n".join(events)
    for level in ["exlo", "lo", "hi"]:
        assert f"level {level} (n_{level}" in text, text
    assert text.count("inverting the outer branch") == 3, text


def test_misuse_is_an_error_not_a_crash(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        # A bad enumeration value, before initialisation.
        with pytest.raises(FMICallException) as e:
            f.setInteger([vr["strategy"]], [7])
        assert e.value.status == fmi2Error
        assert "strategy" in inst.last() and "7" in inst.last()
        with pytest.raises(FMICallException):
            f.setInteger([vr["level_high"]], [-1])
        assert "level_high" in inst.last()
        inst.init()
        # An unknown value reference.
        with pytest.raises(FMICallException):
            f.getReal([4242])
        assert "unknown value reference 4242" in inst.last()
        # A fixed parameter after initialisation.
        with pytest.raises(FMICallException):
            f.setReal([vr["lim"]], [0.1])
        assert '"lim"' in inst.last() and "fixed parameter" in inst.last()
        # NaN and infinite inputs, named.
        with pytest.raises(FMICallException):
            f.setReal([vr["transmission"]], [float("nan")])
        assert '"transmission"' in inst.last() and "NaN" in inst.last()
        with pytest.raises(FMICallException):
            f.setReal([vr["rho_dot_true"]], [float("inf")])
        assert '"rho_dot_true"' in inst.last()
        # Rejected calls had no effect: the instance still steps, with a negative input.
        f.setReal([vr["transmission"]], [-0.5])
        f.doStep(currentCommunicationPoint=0.0, communicationStepSize=DT)
        assert f.getReal([vr["transmission_filtered"]])[0] < 0
        # A whole multiple of dt is m samples; anything else is an error naming h and dt.
        f.doStep(currentCommunicationPoint=DT, communicationStepSize=3 * DT)
        with pytest.raises(FMICallException):
            f.doStep(currentCommunicationPoint=4 * DT, communicationStepSize=1.5 * DT)
        assert "h = 1.5e-6 s" in inst.last() and "dt = 1e-6 s" in inst.last(), inst.last()


def test_outputs_read_in_initialization_mode_are_what_the_first_step_sees(md, unzipdir, vr):
    """Every output is `initial="calculated"`, readable in Initialization Mode (libcosim
    and Ecos read every connected output there): the values fmi2ExitInitializationMode
    gives from what is set by then, and reading them changes nothing that follows."""
    getters = {"Real": "getReal", "Integer": "getInteger", "Enumeration": "getInteger",
               "Boolean": "getBoolean"}
    outputs = [v for v in md.modelVariables if v.causality == "output"]

    def read(f):
        return {v.name: getattr(f, getters[v.type])([v.valueReference])[0] for v in outputs}

    transmission = np.random.default_rng(5).uniform(0.0, 0.4, 300)

    def session(read_in_init):
        with Instance(md, unzipdir) as inst:
            f = inst.fmu
            f.setupExperiment(startTime=0.0)
            f.enterInitializationMode()
            early = None
            if read_in_init:
                first = read(f)
                # A parameter set after a read moves what the next read sees.
                f.setReal([vr["n_exlo"]], [0.1])
                early = read(f)
                assert (first["drive"], early["drive"]) == (0.05, 0.1)
            else:
                f.setReal([vr["n_exlo"]], [0.1])
            f.exitInitializationMode()
            return early, read(f), run(inst, vr, transmission)

    early, after, rows = session(read_in_init=True)
    assert early == after
    again = session(read_in_init=False)[2]
    assert all(np.array_equal(rows[n], again[n]) for n in rows)


def test_bad_parameter_fails_initialisation_with_its_name(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        inst.fmu.setReal([vr["slope_window"]], [40.5e-6])
        with pytest.raises(FMICallException):
            inst.init()
        assert "slope_window" in inst.last() and "whole number of samples" in inst.last()
    with Instance(md, unzipdir) as inst:
        with pytest.raises(FMICallException):
            inst.fmu.setReal([vr["n_hi"]], [25.0])
        assert '"n_hi"' in inst.last() and "outside its range" in inst.last()


def test_fmu_state_get_set_and_serialize_reproduce_outputs(md, unzipdir, vr):
    rng = np.random.default_rng(7)
    T = 0.03 + 0.03 * rng.standard_normal(800)
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        f.setInteger([vr["strategy"]], [NAIVE])
        inst.init()
        run(inst, vr, T[:200])
        state = f.getFMUstate()
        first = run(inst, vr, T[200:], k_from=200)
        assert first["window_ready"].any() and first["switch_count"][-1] > 1
        f.setFMUstate(state)
        again = run(inst, vr, T[200:], k_from=200)
        blob = f.serializeFMUstate(state)
        f.freeFMUstate(state)
    for name in first:
        assert np.array_equal(first[name], again[name]), name
    with Instance(md, unzipdir, name="other") as inst:
        f = inst.fmu
        inst.init()  # default strategy: the state restores the parameters too
        restored = f.deSerializeFMUstate(blob)
        f.setFMUstate(restored)
        assert f.getInteger([vr["strategy"]])[0] == NAIVE
        third = run(inst, vr, T[200:], k_from=200)
        f.freeFMUstate(restored)
        broken = bytearray(blob)
        broken[len(broken) // 2] ^= 0xFF
        with pytest.raises(FMICallException):
            f.deSerializeFMUstate(bytes(broken))
    for name in first:
        assert np.array_equal(first[name], third[name]), name
