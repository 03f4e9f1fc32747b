"""What the fmpy-based tests share: an FMU2Slave instance with a recording logger, the
callbacks and the typed access under it, and FMUs extracted for the low-level API."""

import pathlib

import fmpy
from fmpy import extract
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    fmi2Discard,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)


def extracted(fmu, tmp_path_factory, name=None):
    """`fmu` extracted into a fresh temporary folder (named `name`, else after the FMU):
    the folder's path, an `unzipDirectory` for FMU2Slave."""
    folder = tmp_path_factory.mktemp(name or pathlib.Path(fmu).stem)
    return extract(str(fmu), unzipdir=str(folder))


def callbacks(logger):
    """fmi2CallbackFunctions with `logger` (an fmi2CallbackLoggerTYPE) and fmpy's
    calloc/free."""
    cb = fmi2CallbackFunctions()
    cb.logger = logger
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
    return cb


def slave(md, unzipdir, name, guid=None):
    """An FMU2Slave of the extracted FMU (not yet instantiated)."""
    return FMU2Slave(
        guid=guid or md.guid,
        unzipDirectory=unzipdir,
        modelIdentifier=md.coSimulation.modelIdentifier,
        instanceName=name,
    )


class Instance:
    """An FMU2Slave (fmpy's low-level API) whose logger records (status, category, message).

    Use as a context manager: instantiated on entry, freed on exit.
    """

    def __init__(self, md, unzipdir, guid=None, name="inst"):
        self.log = []

        def logger(env, instance_name, status, category, message):
            # The export layer doubles '%' so printf-style loggers print the text as is.
            self.log.append((status, category.decode(), message.decode().replace("%%", "%")))

        self.callbacks = callbacks(fmi2CallbackLoggerTYPE(logger))
        self.fmu = slave(md, unzipdir, name, guid)

    def __enter__(self):
        self.fmu.instantiate(callbacks=self.callbacks)
        return self

    def __exit__(self, *exc):
        self.fmu.freeInstance()

    def init(self, t0=0.0):
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def last(self):
        """The last logged message ('' if none)."""
        return self.log[-1][2] if self.log else ""

    def messages(self):
        return "\n".join(m for _, _, m in self.log)


def set_value(fmu, variable, value):
    """Sets a ScalarVariable (of fmpy's model description) through the call of its type."""
    vr = [variable.valueReference]
    if variable.type == "Real":
        fmu.setReal(vr, [float(value)])
    elif variable.type in ("Integer", "Enumeration"):
        fmu.setInteger(vr, [int(value)])
    elif variable.type == "Boolean":
        fmu.setBoolean(vr, [bool(value)])
    else:
        fmu.setString(vr, [str(value)])


def get_value(fmu, variable):
    """A ScalarVariable's value as a Python float, int, bool or str."""
    vr = [variable.valueReference]
    if variable.type == "Real":
        return fmu.getReal(vr)[0]
    if variable.type in ("Integer", "Enumeration"):
        return fmu.getInteger(vr)[0]
    if variable.type == "Boolean":
        return bool(fmu.getBoolean(vr)[0])
    return fmu.getString(vr)[0].decode()


def stepped(f, t, h):
    """One doStep of an FMU2Slave; False once the FMU has ended the run (fmi2Discard)."""
    try:
        f.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        return True
    except FMICallException as e:
        if e.status == fmi2Discard:
            return False
        raise
