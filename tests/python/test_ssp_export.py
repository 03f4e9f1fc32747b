"""`composer export-ssp`: the archive's SystemStructure.ssd validates against the SSP 1.0
schemas that fmpy ships (fmpy/ssp/schema, through fmpy.ssp.ssd.read_ssd(validate=True)),
and carries the components, connections, start values and the FMUs byte for byte.
"""

import subprocess
import zipfile

import pytest
from fmpy.ssp.ssd import read_ssd


@pytest.mark.parametrize("system,sets", [("WaitCycle3D", ["seed=8"]), ("FrozenAtom", [])])
def test_exported_ssd_validates_and_carries_the_system(
        project_root, fmu_dir, composer_bin, tmp_path, system, sets):
    out = tmp_path / f"{system}.ssp"
    args = [str(composer_bin), "export-ssp", str(project_root / "examples" / f"{system}.mo"),
            "-o", str(out)]
    for s in sets:
        args += ["--set", s]
    subprocess.run(args, check=True, capture_output=True)
    ssd = read_ssd(str(out), validate=True)
    assert ssd.name == system
    assert [e.name for e in ssd.system.elements] == ["plant", "controller"]
    assert len(ssd.system.connections) == 5
    with zipfile.ZipFile(out) as z:
        for t in ["AtomCavity", "FeedbackController"]:
            assert z.read(f"resources/{t}.fmu") == (fmu_dir / f"{t}.fmu").read_bytes()
        text = z.read("SystemStructure.ssd").decode()
    assert 'type="composer.experiment"><Experiment stepSize="1e-6"/>' in text
    if sets:
        assert '<ssv:Parameter name="seed"><ssv:Integer value="8"/>' in text
