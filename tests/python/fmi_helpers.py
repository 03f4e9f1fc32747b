"""What the fmpy-based tests share: an FMU2Slave instance with a recording logger."""

import fmpy
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    fmi2Discard,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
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

        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = fmi2CallbackLoggerTYPE(logger)
        self.callbacks.allocateMemory = fmi2CallbackAllocateMemoryTYPE(fmpy.calloc)
        self.callbacks.freeMemory = fmi2CallbackFreeMemoryTYPE(fmpy.free)
        self.fmu = FMU2Slave(
            guid=guid or md.guid,
            unzipDirectory=unzipdir,
            modelIdentifier=md.coSimulation.modelIdentifier,
            instanceName=name,
        )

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


def stepped(f, t, h):
    """One doStep of an FMU2Slave; False once the FMU has ended the run (fmi2Discard)."""
    try:
        f.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        return True
    except FMICallException as e:
        if e.status == fmi2Discard:
            return False
        raise
