"""`composer run` on a system whose FMU cannot be used fails before the run, naming the
FMU and the fix, and leaves nothing behind (no CSV, no .part).

The system is examples/PlantOnly.mo, copied into a folder of its own (so no checkout's
target/fmu/ is found) beside a broken AtomCavity.fmu made from the packaged one: missing,
not a zip, without binaries/linux64/, or with a modelDescription.xml whose GUID is not
the binary's.
"""

import os
import re
import shutil
import subprocess
import zipfile

import pytest


def copy_fmu(src, dst, drop=(), edit=None):
    """`src` rewritten to `dst` without the entries under `drop`, the model description
    passed through `edit`."""
    with zipfile.ZipFile(src) as z, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as out:
        for entry in z.infolist():
            if entry.filename.startswith(drop):
                continue
            data = z.read(entry)
            if edit and entry.filename == "modelDescription.xml":
                data = edit(data)
            out.writestr(entry, data)


def missing(src, dst):
    """No AtomCavity.fmu at all."""


def not_a_zip(src, dst):
    dst.write_text("this is not an FMU\n")


def no_binary(src, dst):
    copy_fmu(src, dst, drop=("binaries/",))


def other_guid(src, dst):
    def edit(xml):
        new, n = re.subn(rb'guid="[^"]*"', b'guid="{00000000-1111-2222-3333-444444444444}"', xml, count=1)
        assert n == 1
        return new
    copy_fmu(src, dst, edit=edit)


CASES = [
    # (how the FMU is broken, exit status, what stderr must say)
    (missing, 2, ["no FMU for the type `AtomCavity`", "cargo xtask fmu", "--fmu-path"]),
    (not_a_zip, 2, ["AtomCavity.fmu", "not a zip archive", "rebuild or replace the FMU"]),
    (no_binary, 1, ["AtomCavity.fmu", "no binary for this platform",
                    "binaries/linux64/AtomCavity.so", "fix:", "cargo xtask fmu"]),
    (other_guid, 1, ["AtomCavity", "GUID mismatch", "{00000000-1111-2222-3333-444444444444}",
                     "rebuild the FMU with `cargo xtask fmu`"]),
]


@pytest.mark.parametrize("spoil, status, needles", CASES, ids=[c[0].__name__ for c in CASES])
def test_an_unusable_fmu_fails_naming_it_and_the_fix_and_writes_nothing(
        spoil, status, needles, project_root, fmu_dir, composer_bin, tmp_path):
    shutil.copy(project_root / "examples" / "PlantOnly.mo", tmp_path)
    spoil(fmu_dir / "AtomCavity.fmu", tmp_path / "AtomCavity.fmu")
    before = sorted(p.name for p in tmp_path.iterdir())
    env = {k: v for k, v in os.environ.items() if k != "COMPOSER_FMU_PATH"}
    r = subprocess.run(
        [str(composer_bin), "run",
         str(tmp_path / "PlantOnly.mo"), "--out", str(tmp_path / "out.csv")],
        capture_output=True, text=True, env=env, timeout=60)
    assert r.returncode == status, r.stderr
    for needle in needles:
        assert needle in r.stderr, f"lacks {needle!r}:\n{r.stderr}"
    assert sorted(p.name for p in tmp_path.iterdir()) == before, "a file was left behind"
