"""`composer export-ssp`: the archive's SystemStructure.ssd validates against the SSP 1.0
schemas that fmpy ships (fmpy/ssp/schema, through fmpy.ssp.ssd.read_ssd(validate=True)),
and carries the components, connections, start values and the FMUs byte for byte, in
both forms of the FMUs (enumerations as FMI 2.0 Enumerations, and as Integers from
`cargo xtask fmu --integer-enums`), every component's start values in one parameter set
named `start`.
"""

import subprocess
import zipfile

import pytest
from fmpy.ssp.ssd import read_ssd


# (system, its --set, its components, its connections): PlantOnly has none, which SSP
# 1.0 writes as no <Connections> element at all (an empty one is invalid).
SYSTEMS = [
    ("WaitCycle3D", ["seed=8"], ["plant", "controller"], 5),
    ("FrozenAtom", [], ["plant", "controller"], 5),
    ("PlantOnly", [], ["plant"], 0),
]


@pytest.mark.parametrize("form", ["enumerations", "integer-enums"])
@pytest.mark.parametrize("system,sets,components,connections", SYSTEMS,
                         ids=[s[0] for s in SYSTEMS])
def test_exported_ssd_validates_and_carries_the_system(
        project_root, fmu_dir, composer_bin, tmp_path, system, sets, components, connections,
        form):
    if form == "integer-enums":
        fmu_dir = fmu_dir / "integer-enums"
    out = tmp_path / f"{system}.ssp"
    args = [str(composer_bin), "export-ssp", str(project_root / "examples" / f"{system}.mo"),
            "-o", str(out), "--fmu-path", str(fmu_dir)]
    for s in sets:
        args += ["--set", s]
    run = subprocess.run(args, check=True, capture_output=True, text=True)
    # Enumeration start values: a note names them and the Integer-form FMUs.
    if form == "enumerations":
        assert "plant.motion" in run.stderr and "--integer-enums" in run.stderr, run.stderr
    else:
        assert run.stderr == ""
    ssd = read_ssd(str(out), validate=True)
    assert ssd.name == system
    assert [e.name for e in ssd.system.elements] == components
    assert len(ssd.system.connections) == connections
    with zipfile.ZipFile(out) as z:
        for t in ["AtomCavity", "FeedbackController"][:len(components)]:
            assert z.read(f"resources/{t}.fmu") == (fmu_dir / f"{t}.fmu").read_bytes()
        text = z.read("SystemStructure.ssd").decode()
    assert 'type="composer.experiment"><Experiment stepSize="1e-6"/>' in text
    if sets:
        assert '<ssv:Parameter name="seed"><ssv:Integer value="8"/>' in text
    assert text.count("<ssd:ParameterBinding>") == len(components)
    assert text.count('<ssv:ParameterSet version="1.0" name="start">') == len(components), text
    # The plant's motion in the FMUs' own form: an item's name, or its Integer value.
    item, value = {"WaitCycle3D": ("three_d", 3), "FrozenAtom": ("frozen", 1),
                   "PlantOnly": ("three_d", 3)}[system]
    motion = {"enumerations": f'<ssv:Enumeration value="{item}"/>',
              "integer-enums": f'<ssv:Integer value="{value}"/>'}[form]
    assert f'<ssv:Parameter name="motion">{motion}' in text
