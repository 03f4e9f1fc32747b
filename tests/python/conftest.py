"""Shared fixtures of the cross-tool tests: where the project, its built FMUs and its
programs are, and the FMU of a test module read and extracted once for its tests."""

import pathlib
import sys

import pytest

import project_helpers


@pytest.fixture(scope="session")
def project_root() -> pathlib.Path:
    """The workspace root (env PROJECT_ROOT, set by `cargo xtask test`)."""
    return project_helpers.project_root()


@pytest.fixture(scope="session")
def fmu_dir(project_root) -> pathlib.Path:
    """`target/fmu`, where `cargo xtask fmu` writes the archives."""
    return project_root / "target" / "fmu"


# --- The project's FMUs, as the str paths fmpy takes ---


def built_fmu(fmu_dir, name) -> str:
    path = fmu_dir / f"{name}.fmu"
    if not path.exists():
        pytest.fail(f"{path} is missing: run `cargo xtask fmu` first")
    return str(path)


@pytest.fixture(scope="session")
def plant_fmu(fmu_dir) -> str:
    """AtomCavity.fmu, the atom-cavity plant."""
    return built_fmu(fmu_dir, "AtomCavity")


@pytest.fixture(scope="session")
def controller_fmu(fmu_dir) -> str:
    """FeedbackController.fmu, the feedback controller."""
    return built_fmu(fmu_dir, "FeedbackController")


@pytest.fixture(scope="session")
def example_fmu(fmu_dir) -> str:
    """Fmi2Example.fmu, the example of the FMI 2.0 export layer."""
    return built_fmu(fmu_dir, "Fmi2Example")


# --- A module's FMU: `md`, `unzipdir` and `vr` are of the module's `fmu` ---


@pytest.fixture(scope="module")
def fmu():
    """The FMU of the module's `md`, `unzipdir` and `vr`: a module that uses them
    overrides this fixture with its FMU, e.g. `def fmu(plant_fmu): return plant_fmu`."""
    pytest.fail("this module uses md, unzipdir or vr but defines no `fmu` fixture")


@pytest.fixture(scope="module")
def md(fmu):
    """fmpy's model description of the module's FMU."""
    from fmpy import read_model_description

    return read_model_description(fmu)


@pytest.fixture(scope="module")
def unzipdir(fmu, tmp_path_factory):
    """The module's FMU extracted once for its tests (a folder per module, so each
    module loads its own copy of the binary)."""
    from fmi_helpers import extracted

    return extracted(fmu, tmp_path_factory)


@pytest.fixture(scope="module")
def vr(md) -> dict:
    """{variable name: value reference} of the module's FMU."""
    return {v.name: v.valueReference for v in md.modelVariables}


# --- Programs ---


@pytest.fixture(scope="session")
def composer_bin(project_root) -> pathlib.Path:
    """target/release/composer (the test fails where it is not built)."""
    return project_helpers.release_binary("composer", project_helpers.COMPOSER_BUILD, project_root)


# --- The foreign FMUs ---


@pytest.fixture(scope="session")
def foreign_fmus(tmp_path_factory) -> dict:
    """The hand-written C FMUs of tests/foreign-fmus/, compiled and zipped afresh in a
    temporary folder: {modelIdentifier: path of <modelIdentifier>.fmu}, all in one folder
    (the tests write their system files beside them)."""
    import foreign_fmus as builder

    # `cc` is there wherever the workspace builds (it links the Rust crates).
    return builder.build_all(tmp_path_factory.mktemp("foreign_fmus"))


@pytest.fixture(scope="session")
def foreign_fmi3_fmus(tmp_path_factory) -> dict:
    """The hand-written FMI 3.0 C FMUs of tests/foreign-fmus-fmi3/, built as
    `foreign_fmus` builds the FMI 2.0 ones."""
    import foreign_fmus as builder

    return builder.build_all(tmp_path_factory.mktemp("foreign_fmi3_fmus"),
                             sources=builder.SOURCES_FMI3)


@pytest.fixture(scope="session")
def foreign_fmu_dir(foreign_fmus) -> pathlib.Path:
    """The folder of the built foreign FMUs (an `--fmu-path`)."""
    return next(iter(foreign_fmus.values())).parent


@pytest.fixture(scope="session")
def closed_loop_py(project_root):
    """examples/python/closed_loop.py imported as a module: the independent fmpy master."""
    sys.path.insert(0, str(project_root / "examples" / "python"))
    try:
        import closed_loop
    finally:
        sys.path.pop(0)
    return closed_loop
