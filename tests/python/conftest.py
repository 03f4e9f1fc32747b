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
