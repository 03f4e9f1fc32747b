"""fmpy against the FMI 2.0 export layer, through the example FMU (Fmi2Example.fmu).

Built by `cargo xtask fmu` (run by `cargo xtask test` before pytest). Checks what an
independent importer sees: a valid archive, simulate_fmu runs at a 1 us communication
step, misuse is an error (fmpy raises) and never a crash, FMU states restore exactly,
the early end stops simulate_fmu cleanly, and instances on many threads are
independent.
"""

import concurrent.futures

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import simulate_fmu  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import (  # noqa: E402
    fmi2Discard,
    fmi2Error,
    fmi2LastSuccessfulTime,
    fmi2Terminated,
)
from fmpy.validation import validate_fmu  # noqa: E402

import fmi_helpers  # noqa: E402

H = 1e-6


@pytest.fixture(scope="module")
def fmu(example_fmu):
    """The FMU of conftest's md, unzipdir and vr."""
    return example_fmu


class Instance(fmi_helpers.Instance):
    """The shared recording instance, plus a run of the example's x."""

    def run(self, vr, t0, n, h=H):
        xs = []
        for i in range(n):
            self.fmu.doStep(currentCommunicationPoint=t0 + i * h, communicationStepSize=h)
            xs.append(self.fmu.getReal([vr["x"]])[0])
        return xs


def test_validate_reports_no_problems(example_fmu):
    assert validate_fmu(example_fmu) == []


def test_model_description_as_fmpy_reads_it(md):
    assert md.fmiVersion == "2.0"
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    assert [u.variable.name for u in md.outputs] == ["x", "steps", "below_half"]
    assert md.defaultExperiment.stepSize == "1e-6" or float(md.defaultExperiment.stepSize) == 1e-6


def test_simulate_fmu_runs_at_one_microsecond(example_fmu):
    result = simulate_fmu(example_fmu, stop_time=1e-3, output_interval=H)
    assert len(result) == 1001
    # sigma = 0: x(t) = exp(-k t) with k = 1000 1/s, exact method.
    np.testing.assert_allclose(result["x"], np.exp(-1e3 * result["time"]), rtol=1e-12)
    assert result["steps"][-1] == 1000
    assert result["below_half"][-1] and not result["below_half"][0]


def test_simulate_fmu_with_start_values_and_noise_is_reproducible(example_fmu):
    sv = {"sigma": 2.0, "seed": 5, "method": 1}
    a = simulate_fmu(example_fmu, stop_time=2e-4, output_interval=H, start_values=sv)
    b = simulate_fmu(example_fmu, stop_time=2e-4, output_interval=H, start_values=sv)
    c = simulate_fmu(example_fmu, stop_time=2e-4, output_interval=H, start_values={**sv, "seed": 6})
    assert np.array_equal(a["x"], b["x"])
    assert not np.array_equal(a["x"], c["x"])


def test_early_end_stops_simulate_fmu_cleanly(example_fmu):
    result = simulate_fmu(
        example_fmu,
        stop_time=1e-3,
        output_interval=H,
        start_values={"end_early": True, "t_end": 2.505e-4},
    )
    assert result["time"][-1] == pytest.approx(2.505e-4, rel=1e-12)
    assert result["time"][-2] == pytest.approx(2.5e-4, rel=1e-9)
    assert result["x"][-1] == pytest.approx(np.exp(-1e3 * 2.505e-4), rel=1e-12)


def test_early_end_low_level(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        f.setBoolean([vr["end_early"]], [True])
        f.setReal([vr["t_end"]], [1.5e-6])
        inst.init()
        f.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
        with pytest.raises(FMICallException) as e:
            f.doStep(currentCommunicationPoint=H, communicationStepSize=H)
        assert e.value.status == fmi2Discard
        assert f.getBooleanStatus(fmi2Terminated)
        assert f.getRealStatus(fmi2LastSuccessfulTime) == 1.5e-6
        f.terminate()


def test_wrong_guid_fails_instantiation(md, unzipdir):
    inst = Instance(md, unzipdir, guid="{00000000-0000-0000-0000-000000000000}")
    with pytest.raises(Exception, match="Failed to instantiate"):
        inst.fmu.instantiate(callbacks=inst.callbacks)
    assert any("GUID mismatch" in m for _, _, m in inst.log), inst.log
    inst.fmu.freeLibrary()


def test_unknown_value_reference_is_an_error(md, unzipdir):
    with Instance(md, unzipdir) as inst:
        inst.init()
        with pytest.raises(FMICallException) as e:
            inst.fmu.getReal([4242])
        assert e.value.status == fmi2Error
        assert "unknown value reference 4242" in inst.last()
        # The rejected call had no effect: the instance still steps.
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)


def test_parameter_after_initialization_is_an_error(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        inst.init()
        with pytest.raises(FMICallException):
            inst.fmu.setReal([vr["k"]], [5.0])
        assert '"k"' in inst.last() and "fixed parameter" in inst.last()
        inst.fmu.setReal([vr["sigma"]], [0.5])  # tunable: allowed
        with pytest.raises(FMICallException):
            inst.fmu.setReal([vr["x"]], [0.5])  # an output
        assert "causality \"output\"" in inst.last()


def test_non_finite_and_out_of_range_inputs_are_errors(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        with pytest.raises(FMICallException):
            inst.fmu.setInteger([vr["method"]], [9])
        assert "not an item of enumeration Method" in inst.last()
        inst.init()
        with pytest.raises(FMICallException):
            inst.fmu.setReal([vr["u"]], [float("nan")])
        assert '"u"' in inst.last() and "NaN" in inst.last()
        with pytest.raises(FMICallException):
            inst.fmu.setReal([vr["u"]], [1e7])
        assert "outside its range [-1000000, 1000000]" in inst.last()


def test_do_step_at_the_wrong_time_is_an_error(md, unzipdir):
    with Instance(md, unzipdir) as inst:
        inst.init()
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
        with pytest.raises(FMICallException):
            inst.fmu.doStep(currentCommunicationPoint=3 * H, communicationStepSize=H)
        assert "does not match the FMU's time" in inst.last()
        with pytest.raises(FMICallException):
            inst.fmu.doStep(currentCommunicationPoint=H, communicationStepSize=-H)


def test_call_in_the_wrong_state_is_an_error(md, unzipdir):
    with Instance(md, unzipdir) as inst:
        with pytest.raises(FMICallException):
            inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
        assert "fmi2DoStep is not allowed in state Instantiated" in inst.last()


def test_panic_in_the_model_is_fatal_not_a_crash(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        inst.fmu.setInteger([vr["panic_at_step"]], [2])
        inst.init()
        inst.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
        with pytest.raises(FMICallException) as e:
            inst.fmu.doStep(currentCommunicationPoint=H, communicationStepSize=H)
        assert e.value.status == 4
        assert "panicked" in inst.last()


def test_fmu_state_get_set_and_serialize_reproduce_outputs(md, unzipdir, vr):
    with Instance(md, unzipdir) as inst:
        f = inst.fmu
        f.setReal([vr["sigma"]], [3.0])
        f.setInteger([vr["seed"]], [99])
        inst.init()
        inst.run(vr, 0.0, 20)
        state = f.getFMUstate()
        first = inst.run(vr, 20 * H, 50)
        f.setFMUstate(state)
        assert inst.run(vr, 20 * H, 50) == first
        blob = f.serializeFMUstate(state)
        f.freeFMUstate(state)
    # A fresh instance continues bit-identically from the serialised state.
    with Instance(md, unzipdir, name="other") as inst:
        f = inst.fmu
        restored = f.deSerializeFMUstate(blob)
        f.setFMUstate(restored)
        assert inst.run(vr, 20 * H, 50) == first
        f.freeFMUstate(restored)
        broken = bytearray(blob)
        broken[len(broken) // 2] ^= 0xFF
        with pytest.raises(FMICallException):
            f.deSerializeFMUstate(bytes(broken))
        assert "checksum" in inst.last()
        with pytest.raises(FMICallException):
            f.deSerializeFMUstate(bytes(blob[:10]))


def test_instances_on_many_threads_are_independent(md, unzipdir, vr):
    def run(seed):
        with Instance(md, unzipdir, name=f"t{seed}") as inst:
            inst.fmu.setReal([vr["sigma"]], [1.0])
            inst.fmu.setInteger([vr["seed"]], [seed])
            inst.init()
            return inst.run(vr, 0.0, 500)

    reference = {s: run(s) for s in (1, 2)}
    with concurrent.futures.ThreadPoolExecutor(max_workers=8) as pool:
        seeds = [1, 2] * 8
        results = list(pool.map(run, seeds))
    for s, xs in zip(seeds, results):
        assert xs == reference[s]
    assert reference[1] != reference[2]


def test_logger_receives_text_not_directives(md, unzipdir):
    # fmpy's logger takes the format argument literally; a "%s"-style call would show
    # "%s" here. The layer doubles '%' instead, so the text arrives intact.
    with Instance(md, unzipdir) as inst:
        with pytest.raises(FMICallException):
            inst.fmu.setDebugLogging(True, ["log%s%n"])
        assert '"log%s%n"' in inst.last()
        assert all("%s" != m for _, _, m in inst.log)
