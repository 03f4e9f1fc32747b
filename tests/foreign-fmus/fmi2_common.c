/* The FMI 2.0 Co-Simulation functions of every foreign test FMU, written once against
 * the FMU's `const Fmu FMU` (fmi2_common.h). The capabilities none of them has are in
 * fmi2_stubs.c. */
#include <stdlib.h>
#include <string.h>

#include "fmi2_common.h"

void log_error(Instance *inst, const char *message) {
    if (!inst->logger)
        return;
    if (inst->fmu->messageAsArgument)
        inst->logger(inst->environment, inst->name, fmi2Error, "logStatusError", "%s", message);
    else
        inst->logger(inst->environment, inst->name, fmi2Error, "logStatusError", message);
}

static fmi2Status refuse(Instance *inst, int direction, VariableType type) {
    const char *message = inst->fmu->refusals[direction][type];
    if (message)
        log_error(inst, message);
    return fmi2Error;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories; (void)categories;
    ((Instance *)c)->loggingOn = loggingOn;
    return fmi2OK;
}

static void *allocate_with_calloc(size_t nobj, size_t size) { return calloc(nobj, size); }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    if (!functions || (FMU.requiresInstanceName && !instanceName) ||
        fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, FMU.guid) != 0)
        return NULL;
    /* The importer's memory functions unless the FMU declares it cannot use them; calloc
     * also where an importer gives none. */
    int callbacks = !FMU.canNotUseMemoryManagementFunctions && functions->allocateMemory &&
                    functions->freeMemory;
    fmi2CallbackAllocateMemory allocate =
        callbacks ? functions->allocateMemory : allocate_with_calloc;
    Instance *inst = allocate(1, FMU.size);
    if (!inst)
        return NULL;
    memset(inst, 0, FMU.size);
    inst->fmu = &FMU;
    inst->logger = functions->logger;
    inst->environment = functions->componentEnvironment;
    inst->release = callbacks ? functions->freeMemory : free;
    const char *name = instanceName ? instanceName : "";
    size_t n = strlen(name) + 1;
    inst->name = allocate(n, 1); /* NULL if that fails: logged as a NULL instanceName */
    if (inst->name)
        memcpy(inst->name, name, n);
    inst->loggingOn = loggingOn;
    if (FMU.instantiate)
        FMU.instantiate(inst);
    return inst;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *inst = c;
    if (!inst)
        return;
    inst->release(inst->name);
    inst->release(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *inst = c;
    inst->toleranceDefined = toleranceDefined != fmi2False;
    inst->tolerance = toleranceDefined ? tolerance : 0.0;
    inst->startTime = startTime;
    inst->stopTimeDefined = stopTimeDefined != fmi2False;
    inst->stopTime = stopTimeDefined ? stopTime : 0.0;
    inst->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    return FMU.enterInitialization ? FMU.enterInitialization(c) : fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    if (FMU.exitInitialization)
        FMU.exitInitialization(c);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) { return FMU.reset ? FMU.reset(c) : fmi2Error; }

static const Variable *find(fmi2ValueReference vr, VariableType type) {
    for (size_t i = 0; i < FMU.nvariables; i++)
        if (FMU.variables[i].vr == vr && FMU.variables[i].type == type)
            return &FMU.variables[i];
    return NULL;
}

/* fmi2Get<Type>: the values in the order asked, up to the first unknown reference. */
static fmi2Status get(Instance *inst, VariableType type, const fmi2ValueReference vr[],
                      size_t nvr, void *values) {
    if (FMU.calculate)
        FMU.calculate(inst);
    for (size_t i = 0; i < nvr; i++) {
        const Variable *v = find(vr[i], type);
        if (!v)
            return refuse(inst, GET, type);
        char *slot = (char *)inst + v->offset;
        switch (type) {
        case REAL: ((fmi2Real *)values)[i] = *(fmi2Real *)slot; break;
        case INTEGER: ((fmi2Integer *)values)[i] = *(int *)slot; break;
        case BOOLEAN: ((fmi2Boolean *)values)[i] = *(int *)slot; break;
        case STRING: ((fmi2String *)values)[i] = slot; break;
        }
    }
    return fmi2OK;
}

/* fmi2Set<Type>: the values in the order given, up to the first that is refused. */
static fmi2Status set(Instance *inst, VariableType type, const fmi2ValueReference vr[],
                      size_t nvr, const void *values) {
    for (size_t i = 0; i < nvr; i++) {
        const Variable *v = find(vr[i], type);
        if (!v || v->access != SETTABLE)
            return refuse(inst, SET, type);
        char *slot = (char *)inst + v->offset;
        switch (type) {
        case REAL: *(fmi2Real *)slot = ((const fmi2Real *)values)[i]; break;
        case INTEGER: *(int *)slot = ((const fmi2Integer *)values)[i]; break;
        /* Stored as 0 or 1, whatever non-zero value fmi2True arrives as. */
        case BOOLEAN: *(int *)slot = ((const fmi2Boolean *)values)[i] != fmi2False; break;
        case STRING: {
            fmi2String s = ((const fmi2String *)values)[i];
            if (!s || strlen(s) >= v->size)
                return refuse(inst, SET, type);
            strcpy(slot, s);
            break;
        }
        }
    }
    if (FMU.changed)
        FMU.changed(inst);
    return fmi2OK;
}

/* The eight typed entry points, each the generic get or set with its type. */
#define GETTER(Name, type, T)                                                              \
    fmi2Status fmi2Get##Name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,  \
                             T value[]) { return get(c, type, vr, nvr, value); }
#define SETTER(Name, type, T)                                                              \
    fmi2Status fmi2Set##Name(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,  \
                             const T value[]) { return set(c, type, vr, nvr, value); }
GETTER(Real, REAL, fmi2Real)
GETTER(Integer, INTEGER, fmi2Integer)
GETTER(Boolean, BOOLEAN, fmi2Boolean)
GETTER(String, STRING, fmi2String)
SETTER(Real, REAL, fmi2Real)
SETTER(Integer, INTEGER, fmi2Integer)
SETTER(Boolean, BOOLEAN, fmi2Boolean)
SETTER(String, STRING, fmi2String)

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *inst = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    fmi2Status status =
        FMU.step ? FMU.step(inst, currentCommunicationPoint, communicationStepSize) : fmi2OK;
    if (status == fmi2OK)
        inst->time = currentCommunicationPoint + communicationStepSize;
    return status;
}

/* Every step completes synchronously: the last successful time is the end of the last
 * step, and the FMU never ends the simulation itself. The other kinds are not there. */
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s != fmi2LastSuccessfulTime)
        return fmi2Error;
    *value = ((Instance *)c)->time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)c;
    if (s != fmi2Terminated)
        return fmi2Error;
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    (void)c; (void)s; (void)value;
    return fmi2Error;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    (void)c; (void)s; (void)value;
    return fmi2Error;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    (void)c; (void)s; (void)value;
    return fmi2Error;
}
