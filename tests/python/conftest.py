"""Shared fixtures of the cross-tool tests: where the project and its built FMUs are."""

import os
import pathlib

import pytest


@pytest.fixture(scope="session")
def project_root() -> pathlib.Path:
    """The workspace root (env PROJECT_ROOT, set by `cargo xtask test`)."""
    root = os.environ.get("PROJECT_ROOT")
    if root:
        return pathlib.Path(root)
    return pathlib.Path(__file__).resolve().parents[2]


@pytest.fixture(scope="session")
def fmu_dir(project_root) -> pathlib.Path:
    """`target/fmu`, where `cargo xtask fmu` writes the archives."""
    return project_root / "target" / "fmu"


@pytest.fixture(scope="session")
def foreign_fmus(tmp_path_factory) -> dict:
    """The hand-written C FMUs of tests/foreign-fmus/, compiled and zipped afresh in a
    temporary folder: {modelIdentifier: path of <modelIdentifier>.fmu}, all in one folder
    (the tests write their system files beside them)."""
    import foreign_fmus as builder

    # `cc` is there wherever the workspace builds (it links the Rust crates).
    return builder.build_all(tmp_path_factory.mktemp("foreign_fmus"))


@pytest.fixture(scope="session")
def foreign_fmu_dir(foreign_fmus) -> pathlib.Path:
    """The folder of the built foreign FMUs (an `--fmu-path`)."""
    return next(iter(foreign_fmus.values())).parent
