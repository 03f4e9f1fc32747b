"""The FMUs and the exported SSP in libcosim (the Open Simulation Platform's master) and
Ecos, two C++ co-simulation masters, against `composer run --jacobi`.

Every system in `examples/` (its first 2000 steps, at its own seed), and three drops that
trigger and switch (a 3D, a 2D and a naive closed loop, run whole): each host runs the
system from the archive `composer export-ssp` writes (the host's own SSP loader) and
from code (the host's API), with the FMUs' Integer form (`cargo xtask fmu
--integer-enums`); every output of every component after every step equals the
composer's Jacobi run bit for bit. The plant's `end_at_escape = false` keeps these runs
going to the stop time in every host. Then the end of a run as each host meets it: at
the escape the plant returns fmi2Discard with fmi2Terminated; libcosim stops there, Ecos
steps on (it does not look at the status), and with `end_at_escape = false` both record
a run whose `escaped` says what happened.

Each host's tests run in one xdist group, so the two hosts run beside each other.
"""

import pathlib

import pytest

import osp_hosts
from project_helpers import cell_is, composer, csv_dicts

try:
    import libcosimpy  # noqa: F401
    import ecospy  # noqa: F401
except (ImportError, OSError) as e:  # ecospy's library needs libtbb.so.12
    pytest.fail(f"libcosimpy or ecospy is not usable ({e}): `cargo xtask test` installs "
                f"them in .venv and Debian's libtbb12", pytrace=False)

# libcosim 0.11 and Ecos 0.7 load FMI 2.0 FMUs only: the FMI 3.0 example is not theirs.
EXAMPLES = sorted(p.stem for p in (pathlib.Path(__file__).parents[2] / "examples").glob("*.mo")
                  if not p.stem.endswith("_FMI3"))
# The communication steps of every example's run (its own stop time is 1-30 ms).
EXAMPLE_STEPS = 2000
# (system, seed, stop time): one drop that triggers in each; the 2D drop is still
# trapped after its first 1.5 ms (the 2D examples run to 30 ms).
DROPS = [
    ("WaitCycle3D", 8, None),
    ("WaitCycle2D", 4, 1.5e-3),
    ("Naive3D", 7, None),
]


def host_params(hosts=osp_hosts.HOSTS):
    return [pytest.param(h, marks=pytest.mark.xdist_group(f"osp_{h}")) for h in hosts]


@pytest.fixture(scope="module")
def integer_fmu_dir(fmu_dir):
    d = fmu_dir / "integer-enums"
    for name in ("AtomCavity", "FeedbackController"):
        if not (d / f"{name}.fmu").exists():
            pytest.fail(f"{d / name}.fmu is missing: run `cargo xtask fmu --integer-enums`")
    return d


class Case:
    """One system at one seed: its exported SSP, its structure and the composer's
    Jacobi run, made once."""

    def __init__(self, composer_bin, fmu_dir, project_root, tmp, system, seed, stop,
                 end_at_escape):
        mo = str(project_root / "examples" / f"{system}.mo")
        sets = ["--fmu-path", str(fmu_dir),
                "--set", f"plant.end_at_escape={str(end_at_escape).lower()}"]
        if seed is not None:
            sets += ["--set", f"seed={seed}"]
        self.ssp = tmp / f"{system}.ssp"
        composer(composer_bin, "export-ssp", mo, "-o", str(self.ssp), *sets)
        self.structure = osp_hosts.read_structure(self.ssp, tmp / "unpacked")
        self.csv = csv = tmp / f"{system}.csv"
        stop_args = ["--stop-time", repr(stop)] if stop else []
        composer(composer_bin, "run", mo, "--jacobi", "--out", str(csv), *sets, *stop_args)
        self.rows = csv_dicts(csv)
        h = self.structure.step
        # The rows at the end of a whole step: a run the plant ends has a last row at
        # its fmi2LastSuccessfulTime, inside a step, which no host records.
        self.steps = [r for k, r in enumerate(self.rows) if float(r["time"]) == k * h][1:]


def make_case(request, tmp_path_factory, system, seed, stop, end_at_escape):
    fx = request.getfixturevalue
    return Case(fx("composer_bin"), fx("integer_fmu_dir"), fx("project_root"),
                tmp_path_factory.mktemp(system), system, seed, stop, end_at_escape)


@pytest.fixture(scope="module", params=DROPS, ids=[s for s, _, _ in DROPS])
def drop(request, tmp_path_factory):
    system, seed, stop = request.param
    return make_case(request, tmp_path_factory, system, seed, stop, end_at_escape=False)


@pytest.fixture(scope="module", params=EXAMPLES)
def example(request, tmp_path_factory):
    return make_case(request, tmp_path_factory, request.param, None, EXAMPLE_STEPS * 1e-6,
                     end_at_escape=False)


def assert_rows_equal(got, want, what):
    assert got, f"{what}: no rows"
    assert set(got[0]) == set(want[0]) - {"time"}, f"{what}: the columns"
    for k, (g, w) in enumerate(zip(got, want), start=1):
        for column, value in g.items():
            assert cell_is(w[column], value), (
                f"{what}: step {k} (t = {w['time']} s), {column}: host {value!r}, "
                f"composer {w[column]}")


def assert_host_runs_as_composer_jacobi(case, host, source):
    steps = len(case.steps)
    run = osp_hosts.HOSTS[host](case.structure, steps, case.ssp if source == "ssp" else None)
    assert run.completed and len(run.rows) == steps, f"{host}: {len(run.rows)} of {steps}"
    assert_rows_equal(run.rows, case.steps, f"{host} from {source}")


@pytest.mark.parametrize("source", ["ssp", "code"])
@pytest.mark.parametrize("host", host_params())
def test_the_host_runs_every_example_as_composer_jacobi_does(example, host, source):
    assert len(example.steps) == EXAMPLE_STEPS
    assert_host_runs_as_composer_jacobi(example, host, source)


@pytest.mark.parametrize("source", ["ssp", "code"])
@pytest.mark.parametrize("host", host_params())
def test_the_host_runs_a_switching_drop_as_composer_jacobi_does(drop, host, source):
    assert_host_runs_as_composer_jacobi(drop, host, source)


@pytest.mark.xdist_group("osp_libcosim")
def test_the_exported_archive_runs_in_the_composer_as_the_system_file(drop, composer_bin,
                                                                       tmp_path):
    """The Integer-form archive the hosts load runs in the composer too: the same CSV as
    the system file, byte for byte."""
    csv = tmp_path / "from_ssp.csv"
    stop = float(drop.rows[-1]["time"])
    composer(composer_bin, "run", str(drop.ssp), "--jacobi", "--out", str(csv),
             "--stop-time", repr(stop))
    assert csv.read_bytes() == drop.csv.read_bytes()


@pytest.fixture(scope="module")
def escaping(request, tmp_path_factory):
    """WaitCycle3D at seed 8, whose atom escapes in step 400 (of 5000), with the plant's
    default end and with end_at_escape = false."""
    return {end: make_case(request, tmp_path_factory, "WaitCycle3D", 8, None, end)
            for end in (True, False)}


@pytest.mark.xdist_group("osp_libcosim")
def test_either_form_of_the_fmus_gives_the_same_csv(escaping, composer_bin, fmu_dir,
                                                     project_root, tmp_path):
    """The FMUs with their enumerations as Enumerations and as Integers are one binary:
    the composer's run of the same system is the same CSV, byte for byte."""
    csv = tmp_path / "enumerations.csv"
    composer(composer_bin, "run", project_root / "examples" / "WaitCycle3D.mo", "--jacobi",
             "--fmu-path", fmu_dir, "--set", "seed=8", "--set", "plant.end_at_escape=false",
             "--out", csv)
    assert csv.read_bytes() == escaping[False].csv.read_bytes()


@pytest.mark.xdist_group("osp_libcosim")
def test_libcosim_stops_at_the_escape_and_with_end_at_escape_false_runs_on(escaping):
    ends = escaping[True]
    assert ends.steps[-1]["plant.escaped"] == "0" and len(ends.steps) == 399
    run = osp_hosts.libcosim_run(ends.structure, 5000, ends.ssp)
    # libcosim reports the plant's step as not complete and stops: the rows before it.
    assert not run.completed and len(run.rows) == 399
    assert_rows_equal(run.rows, ends.steps, "libcosim, the default end")

    on = escaping[False]
    run = osp_hosts.libcosim_run(on.structure, 5000, on.ssp)
    assert run.completed and len(run.rows) == 5000
    assert_rows_equal(run.rows, on.steps, "libcosim, end_at_escape = false")
    assert_frozen_after_the_escape(run.rows, at=400)


@pytest.mark.xdist_group("osp_Ecos")
def test_ecos_steps_past_the_escape_and_with_end_at_escape_false_says_so(escaping):
    ends = escaping[True]
    run = osp_hosts.ecos_run(ends.structure, 1000, ends.ssp)
    # Ecos steps on after the plant's fmi2Discard (it does not look at the status): its
    # rows up to the escape are the composer's; the plant's outputs then stay as they
    # were at the escape, `escaped` true.
    assert run.completed and len(run.rows) == 1000
    assert_rows_equal(run.rows[:399], ends.steps, "Ecos, the default end")
    assert_frozen_after_the_escape(run.rows, at=400)

    on = escaping[False]
    run = osp_hosts.ecos_run(on.structure, 5000, on.ssp)
    assert_rows_equal(run.rows, on.steps, "Ecos, end_at_escape = false")
    assert_frozen_after_the_escape(run.rows, at=400)


def assert_frozen_after_the_escape(rows, at):
    """`escaped` turns true in step `at`, and every plant output stays as it was then."""
    escaped = [k for k, r in enumerate(rows, start=1) if r["plant.escaped"]]
    assert escaped and escaped[0] == at, f"escaped first in step {escaped[:1]}"
    assert len(escaped) == len(rows) - at + 1, "escaped stays true"
    plant = [c for c in rows[0] if c.startswith("plant.")]
    frozen = {c: rows[at - 1][c] for c in plant}
    for k in range(at, len(rows)):
        assert {c: rows[k][c] for c in plant} == frozen, f"step {k + 1}"
