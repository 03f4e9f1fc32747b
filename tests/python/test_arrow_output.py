"""`composer run --out FILE.arrow`: the Arrow IPC file format (Feather v2), read back by
pandas (`read_feather`), polars (`read_ipc`) and pyarrow, equals the CSV of the same run
bit for bit, each column in its variable's type; a run that fails leaves its rows up to
the failure readable in `FILE.arrow.part`.
"""

import pandas as pd
import polars as pl
import pyarrow as pa
import pyarrow.ipc
import pytest

from project_helpers import cell_is, composer, csv_table


# Each library's reading of an Arrow file as {column: list of Python values}.
READERS = {
    "pandas": lambda p: {c: s.tolist() for c, s in pd.read_feather(p).items()},
    "polars": lambda p: pl.read_ipc(p).to_dict(as_series=False),
    "pyarrow": lambda p: pa.ipc.open_file(p).read_all().to_pydict(),
}


def assert_same_as_csv(table, header, rows):
    assert list(table) == header
    for k, column in enumerate(header):
        got, want = table[column], [r[k] for r in rows]
        assert len(got) == len(want), column
        for i, (g, w) in enumerate(zip(got, want)):
            assert cell_is(w, g), f"{column}, row {i}: Arrow {g!r}, CSV {w}"


@pytest.fixture(scope="module")
def closed_loop(composer_bin, project_root, tmp_path_factory):
    """WaitCycle3D at seed 8 (its atom escapes after 274 steps) as CSV and as Arrow."""
    tmp = tmp_path_factory.mktemp("arrow")
    mo = str(project_root / "examples" / "WaitCycle3D.mo")
    out = {}
    for ext in ("csv", "arrow"):
        out[ext] = tmp / f"drop8.{ext}"
        composer(composer_bin, "run", mo, "--set", "seed=8", "--out", out[ext])
    return out


@pytest.mark.parametrize("reader", list(READERS))
def test_the_arrow_file_reads_back_as_the_csv_bit_for_bit(closed_loop, reader):
    header, rows = csv_table(closed_loop["csv"])
    assert len(rows) == 275
    assert_same_as_csv(READERS[reader](str(closed_loop["arrow"])), header, rows)


def test_each_column_has_its_variables_type(closed_loop):
    schema = pa.ipc.open_file(str(closed_loop["arrow"])).schema
    types = {f.name: f.type for f in schema}
    assert types["time"] == pa.float64() and types["plant.rho"] == pa.float64()
    # An Enumeration travels as its Integer; Integers are Int32, Booleans Boolean.
    assert types["controller.level"] == pa.int32()
    assert types["controller.switch_count"] == pa.int32()
    assert types["controller.triggered"] == pa.bool_()
    assert types["plant.escaped"] == pa.bool_()
    df = pd.read_feather(str(closed_loop["arrow"]))
    assert str(df["controller.level"].dtype) == "int32"
    assert str(df["controller.triggered"].dtype) == "bool"


def test_a_failed_run_leaves_its_rows_readable_in_the_part_file(
        composer_bin, fmu_dir, example_fmu, tmp_path):
    """Fmi2Example panics in its 50th step: fmi2Fatal ends the run, the rows before it
    are in FILE.arrow.part, a complete Arrow file, as FILE.csv.part has them."""
    mo = tmp_path / "Fails.mo"
    mo.write_text(
        'model Fails "a run that fails in its 50th step"\n'
        "  Fmi2Example ou(seed = 3, sigma = 2, x0 = 1, u = 0, panic_at_step = 50);\n"
        "  annotation(experiment(StartTime = 0, StopTime = 1e-3, Interval = 1e-5));\n"
        "end Fails;\n")
    parts = {}
    for ext in ("csv", "arrow"):
        out = tmp_path / f"fails.{ext}"
        run = composer(composer_bin, "run", mo, "--fmu-path", fmu_dir, "--out", out,
                       check=False)
        assert run.returncode != 0 and not out.exists()
        parts[ext] = tmp_path / f"fails.{ext}.part"
        assert str(parts[ext]) in run.stderr, run.stderr
    header, rows = csv_table(parts["csv"])
    assert len(rows) == 50, "the start row and the 49 steps before the failure"
    table = pa.ipc.open_file(str(parts["arrow"])).read_all()
    assert table.schema.field("ou.steps").type == pa.int32()
    assert table.schema.field("ou.below_half").type == pa.bool_()
    assert_same_as_csv(table.to_pydict(), header, rows)


def test_parquet_is_refused_with_the_format_to_use(composer_bin, project_root, tmp_path):
    out = tmp_path / "run.parquet"
    run = composer(composer_bin, "run", project_root / "examples" / "PlantOnly.mo",
                   "--out", out, check=False)
    assert run.returncode == 2, run.stderr
    assert "--out" in run.stderr and ".arrow" in run.stderr, run.stderr
    assert not out.exists() and not (tmp_path / "run.parquet.part").exists()
