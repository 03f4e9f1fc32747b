"""The shipped system files stay genuine Modelica: rumoca, an independent Modelica
compiler (PyPI `rumoca`, pinned in tests/requirements.txt), must parse every `.mo` under
`examples/` and every ```modelica block of cosim-system/SYSTEM_LANGUAGE.md without a
diagnostic.

`rumoca.format` parses only (it raises on any syntax error); `rumoca.validate_source`
adds its own checks (e.g. `end` names). A broken copy of one file must fail both, so
the check cannot pass vacuously.
"""

import re

import pytest
import rumoca



def system_files(root):
    return sorted((root / "examples").glob("*.mo"))


def doc_blocks(root):
    text = (root / "cosim-system" / "SYSTEM_LANGUAGE.md").read_text()
    return re.findall(r"```modelica\n(.*?)```", text, re.S)


def assert_genuine(source, name):
    diagnostics = rumoca.validate_source(source, filename=name)
    assert not diagnostics, "\n".join(d.message for d in diagnostics)
    rumoca.format(source, filename=name)


def test_every_example_is_modelica(project_root):
    files = system_files(project_root)
    assert len(files) == 14, files
    for path in files:
        assert_genuine(path.read_text(), path.name)


def test_the_grammar_documents_examples_are_modelica(project_root):
    blocks = doc_blocks(project_root)
    assert blocks
    for i, block in enumerate(blocks):
        assert_genuine(block, f"SYSTEM_LANGUAGE.md block {i + 1}")


@pytest.mark.parametrize(
    "old, new",
    [
        ('"the plant\'s random stream: one atom drop per seed";', '"the plant\'s random stream: one atom drop per seed"'),
        ("Strategy.wait_cycle", "Strategy.constant"),
        ("end WaitCycle3D;", "end WaitCycle;"),
    ],
)
def test_rumoca_rejects_a_broken_copy(project_root, old, new):
    source = (project_root / "examples" / "WaitCycle3D.mo").read_text()
    assert old in source
    broken = source.replace(old, new, 1)
    assert rumoca.validate_source(broken, filename="broken.mo")
    with pytest.raises(Exception):
        rumoca.format(broken, filename="broken.mo")
