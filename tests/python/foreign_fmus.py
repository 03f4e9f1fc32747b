"""Builds the FMUs of tests/foreign-fmus/: small FMI 2.0 Co-Simulation FMUs written in C
by hand, not by this project, each with its own modelDescription.xml written as other
tools write them.

Each folder holds the C sources and the modelDescription.xml of one FMU: its variables,
equations and whatever else is its own. What they share sits beside the folders:
fmi2_min.h (the FMI 2.0 types), fmi2_common.h and fmi2_common.c (every FMI function,
written once against the FMU's description of itself) and fmi2_stubs.c (the
capabilities none of them has). `build_all(dest)` compiles every folder with
`cc -shared -fPIC -O2 -I tests/foreign-fmus -o <modelIdentifier>.so *.c
tests/foreign-fmus/*.c` and zips modelDescription.xml and
binaries/linux64/<modelIdentifier>.so into dest/<modelIdentifier>.fmu.

tests/foreign-fmus-fmi3/ holds the FMI 3.0 ones (`SOURCES_FMI3`): each folder one
self-contained C file with its own FMI 3.0 types and all 75 functions, zipped with
binaries/x86_64-linux/ (the platform follows the modelDescription's fmiVersion).
"""

import pathlib
import re
import shutil
import subprocess
import zipfile

SOURCES = pathlib.Path(__file__).resolve().parents[1] / "foreign-fmus"
SOURCES_FMI3 = pathlib.Path(__file__).resolve().parents[1] / "foreign-fmus-fmi3"


def platform(folder: pathlib.Path) -> str:
    """The binaries folder of the FMU's standard: linux64 (FMI 2.0), x86_64-linux (3.0)."""
    text = (folder / "modelDescription.xml").read_text()
    return "x86_64-linux" if re.search(r'fmiVersion="3\.', text) else "linux64"


def model_identifier(folder: pathlib.Path) -> str:
    """The CoSimulation modelIdentifier of the folder's modelDescription.xml."""
    text = (folder / "modelDescription.xml").read_text()
    m = re.search(r'<CoSimulation\b[^>]*?\bmodelIdentifier="([^"]+)"', text, re.S)
    if not m:
        raise ValueError(f"{folder}/modelDescription.xml has no CoSimulation modelIdentifier")
    return m.group(1)


def folders(sources: pathlib.Path = SOURCES):
    """The FMU folders: those with a modelDescription.xml."""
    return sorted(p for p in sources.iterdir() if (p / "modelDescription.xml").is_file())


def build(folder: pathlib.Path, dest: pathlib.Path, cc: str = "cc") -> pathlib.Path:
    """Compiles `folder` and writes dest/<modelIdentifier>.fmu; returns its path."""
    mid = model_identifier(folder)
    work = dest / "build" / folder.name
    if work.exists():
        shutil.rmtree(work)
    work.mkdir(parents=True)
    lib = work / f"{mid}.so"
    sources = sorted(str(p.name) for p in folder.glob("*.c"))
    if not sources:
        raise ValueError(f"{folder} has no C sources")
    # The shared sources of the folder above, compiled into every FMU.
    shared = sorted(str(p) for p in folder.parent.glob("*.c"))
    r = subprocess.run([cc, "-shared", "-fPIC", "-O2", "-I", str(folder.parent), "-o", str(lib),
                        *sources, *shared],
                       cwd=folder, capture_output=True, text=True)
    if r.returncode != 0:
        raise RuntimeError(f"compiling {folder.name} failed:\n{r.stdout}{r.stderr}")
    fmu = dest / f"{mid}.fmu"
    with zipfile.ZipFile(fmu, "w", zipfile.ZIP_DEFLATED) as z:
        z.write(folder / "modelDescription.xml", "modelDescription.xml")
        z.write(lib, f"binaries/{platform(folder)}/{mid}.so")
    return fmu


def build_all(dest: pathlib.Path, cc: str = "cc", sources: pathlib.Path = SOURCES) -> dict:
    """Every FMU of `sources` (tests/foreign-fmus/) built into `dest`: {modelIdentifier:
    path}."""
    dest.mkdir(parents=True, exist_ok=True)
    built = {}
    for folder in folders(sources):
        fmu = build(folder, dest, cc)
        built[fmu.stem] = fmu
    # The build folder is not an FMU folder: keep `dest` a clean FMU path.
    shutil.rmtree(dest / "build", ignore_errors=True)
    return built
