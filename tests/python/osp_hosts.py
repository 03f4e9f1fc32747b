"""Two C++ co-simulation masters driven from Python: libcosim, the Open Simulation
Platform's (PyPI `libcosimpy`), and Ecos (PyPI `ecospy`, which needs Debian's `libtbb12`).

Each runs a system either from an exported SSP archive (the host's own SSP loader) or
from code (the host's API: its components, connections and start values taken from
that archive's SystemStructure.ssd), for a number of communication steps, and returns
one row per completed step: {`component.variable`: value} of every output of every
component, read through the host after the step. Both hosts couple by Jacobi (every
component steps from t_n with the inputs of t_n, then the outputs are transferred), as
`composer run --jacobi` does.

The hosts read no FMI 2.0 Enumeration variable, so they run the FMUs' Integer form
(`cargo xtask fmu --integer-enums`): the same binaries, every value an Integer.
"""

import dataclasses
import math
import pathlib
import xml.etree.ElementTree as ET
import zipfile

from fmpy import read_model_description
from fmpy.ssp.ssd import read_ssd

# The parameter set every component's binding is named with in an exported SSP
# (cosim_system::ssp::PARAMETER_SET).
PARAMETER_SET = "start"


@dataclasses.dataclass
class Component:
    name: str
    fmu: pathlib.Path
    # name -> fmpy ScalarVariable
    variables: dict
    # [(name, value)] of the component's parameter set, value a float, int or bool
    start: list


@dataclasses.dataclass
class Structure:
    """What an exported SSP says: components, connections, the communication step."""

    components: list
    # [((component, output), (component, input))]
    connections: list
    step: float

    def component(self, name):
        return next(c for c in self.components if c.name == name)

    def outputs(self):
        """(component, variable) of every output, in the components' order."""
        return [(c, v) for c in self.components for v in c.variables.values()
                if v.causality == "output"]


def read_structure(ssp, unpack_dir) -> Structure:
    """The structure of the exported archive `ssp` (fmpy's SSD reader), its FMUs unpacked
    into `unpack_dir`."""
    unpack_dir = pathlib.Path(unpack_dir)
    with zipfile.ZipFile(ssp) as z:
        z.extractall(unpack_dir)
    ssd = read_ssd(str(ssp))
    parse = {"Real": float, "Integer": int, "Boolean": lambda s: s == "true"}
    components = []
    for c in ssd.system.elements:
        fmu = unpack_dir / c.source
        md = read_model_description(str(fmu))
        start = [(p.name, parse[p.type](p.value))
                 for b in c.parameterBindings for s in b.parameterValues for p in s.parameters]
        components.append(Component(c.name, fmu, {v.name: v for v in md.modelVariables},
                                    start))
    connections = [((k.startElement, k.startConnector), (k.endElement, k.endConnector))
                   for k in ssd.system.connections]
    # The step is in the export's `composer.experiment` annotation, which fmpy does not
    # read.
    root = ET.parse(unpack_dir / "SystemStructure.ssd").getroot()
    (step,) = [float(a.get("stepSize")) for a in root.iter("Experiment")]
    return Structure(components, connections, step)


@dataclasses.dataclass
class Run:
    # one {column: value} per completed step, the first after step 1
    rows: list
    # False when the host stopped before the steps asked for (a step failed)
    completed: bool


def value_type(v):
    if v.type == "Enumeration":
        raise ValueError(f"`{v.name}` is an Enumeration, which libcosim and Ecos do not "
                         f"read: export the SSP with the FMUs of `cargo xtask fmu "
                         f"--integer-enums`")
    return v.type


# --- libcosim ---


def libcosim_run(structure: Structure, steps: int, ssp=None) -> Run:
    """`steps` communication steps in libcosim: from the archive `ssp` (its SSP loader,
    each component's first parameter set) or, without it, from code."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level

    log_output_level(CosimLogLevel.ERROR)
    step_ns = round(structure.step * 1e9)
    assert math.isclose(step_ns * 1e-9, structure.step), "libcosim's step is whole ns"
    if ssp is not None:
        ex = CosimExecution.from_ssp_file(str(ssp), step_size=step_ns)
        index = {c.name: ex.slave_index_from_instance_name(c.name)
                 for c in structure.components}
    else:
        ex = CosimExecution.from_step_size(step_size=step_ns)
        index = {c.name: ex.add_local_slave(CosimLocalSlave(fmu_path=str(c.fmu),
                                                            instance_name=c.name))
                 for c in structure.components}
        for (a, out), (b, inp) in structure.connections:
            va = structure.component(a).variables[out]
            vb = structure.component(b).variables[inp]
            ty = value_type(va)
            args = (index[a], va.valueReference, index[b], vb.valueReference)
            if ty == "Real":
                status = ex.connect_real_variables(*args)
            elif ty == "Integer":
                # libcosimpy 0.0.6's connect_integer_variables calls a method it names
                # differently; the C function it wraps is the one called here.
                status = ex._CosimExecution__connect_int_variables(
                    ex._CosimExecution__ptr, *args)
            else:
                status = ex.connect_boolean_variables(*args)
            assert status == 0, f"libcosim: connecting {a}.{out} to {b}.{inp}"
        for c in structure.components:
            for name, value in c.start:
                v = c.variables[name]
                set_initial = {"Real": ex.real_initial_value,
                               "Integer": ex.integer_initial_value,
                               "Boolean": ex.boolean_initial_value}[value_type(v)]
                assert set_initial(index[c.name], v.valueReference, value), \
                    f"libcosim: start value of {c.name}.{name}"
    observer = CosimObserver.create_last_value()
    ex.add_observer(observer)
    read = {"Real": observer.last_real_values, "Integer": observer.last_integer_values,
            "Boolean": observer.last_boolean_values}
    by_type = {}
    for c, v in structure.outputs():
        by_type.setdefault((c.name, value_type(v)), []).append(v)
    rows = []
    for _ in range(steps):
        if not ex.step():
            return Run(rows, completed=False)
        row = {}
        for (name, ty), vs in by_type.items():
            values = read[ty](index[name], [v.valueReference for v in vs])
            row.update({f"{name}.{v.name}": x for v, x in zip(vs, values)})
        rows.append(row)
    return Run(rows, completed=True)


# --- Ecos ---


def ecos_run(structure: Structure, steps: int, ssp=None) -> Run:
    """`steps` communication steps in Ecos: from the archive `ssp` (its SSP loader, the
    parameter set named PARAMETER_SET applied) or, without it, from code."""
    from ecospy import EcosSimulation, EcosSimulationStructure
    from ecospy.lib import EcosLib

    EcosLib().set_log_level("warn")
    if ssp is not None:
        sim = EcosSimulation(step_size=structure.step, ssp_path=str(ssp))
    else:
        ss = EcosSimulationStructure()
        for c in structure.components:
            ss.add_model(c.name, str(c.fmu))
        for (a, out), (b, inp) in structure.connections:
            ty = value_type(structure.component(a).variables[out])
            connect = {"Real": ss.make_real_connection, "Integer": ss.make_int_connection,
                       "Boolean": ss.make_bool_connection}[ty]
            connect(f"{a}::{out}", f"{b}::{inp}")
        ss.add_parameter_set(PARAMETER_SET, {f"{c.name}::{name}": value
                                             for c in structure.components
                                             for name, value in c.start})
        sim = EcosSimulation(step_size=structure.step, structure=ss)
    sim.init(parameter_set=PARAMETER_SET)
    outputs = [(f"{c.name}::{v.name}", f"{c.name}.{v.name}",
                {"Real": sim.get_real, "Integer": sim.get_integer,
                 "Boolean": sim.get_bool}[value_type(v)])
               for c, v in structure.outputs()]
    rows = []
    for _ in range(steps):
        sim.step(1)
        rows.append({column: get(ident) for ident, column, get in outputs})
    sim.terminate()
    return Run(rows, completed=True)


HOSTS = {"libcosim": libcosim_run, "Ecos": ecos_run}
