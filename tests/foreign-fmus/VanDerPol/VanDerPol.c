/* The Van der Pol oscillator as a Co-Simulation FMU whose modelDescription.xml is
 * written the way OpenModelica writes one (modelName with spaces, modelIdentifier
 * VanDerPol, per-type value references from 0):
 *
 *   der(x0) = x1,   der(x1) = mu (1 - x0^2) x1 - x0
 *
 * integrated by forward Euler with ceil(h / 1e-3) equal substeps per communication
 * step h. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "../fmi2_min.h"
#include "../fmi2_stubs.h"

#define GUID "{8c4e810f-3df3-4a00-8276-176fa3c9f9e0}"
#define MAX_SUBSTEP 1e-3

enum { VR_x0 = 0, VR_x1 = 1, VR_der_x0 = 2, VR_der_x1 = 3, VR_mu = 4 };

typedef struct {
    const fmi2CallbackFunctions *cb;
    double r[5];
    double time;
    int loggingOn;
    char name[128];
} Data;

static void derivatives(Data *d) {
    d->r[VR_der_x0] = d->r[VR_x1];
    d->r[VR_der_x1] = d->r[VR_mu] * (1.0 - d->r[VR_x0] * d->r[VR_x0]) * d->r[VR_x1] - d->r[VR_x0];
}

static fmi2Status refuse(Data *d, const char *what) {
    if (d->cb->logger)
        d->cb->logger(d->cb->componentEnvironment, d->name, fmi2Error, "logStatusError",
                      "%s", what);
    return fmi2Error;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories; (void)categories;
    ((Data *)c)->loggingOn = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    if (!functions || fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, GUID) != 0)
        return NULL;
    Data *d = functions->allocateMemory(1, sizeof(Data));
    if (!d)
        return NULL;
    d->cb = functions;
    d->loggingOn = loggingOn;
    strncpy(d->name, instanceName ? instanceName : "", sizeof d->name - 1);
    d->r[VR_x0] = 2.0;
    d->r[VR_x1] = 0.0;
    d->r[VR_mu] = 1.0;
    derivatives(d);
    return d;
}

void fmi2FreeInstance(fmi2Component c) {
    Data *d = c;
    if (d)
        d->cb->freeMemory(d);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((Data *)c)->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    derivatives(c);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c) {
    Data *d = c;
    d->r[VR_x0] = 2.0;
    d->r[VR_x1] = 0.0;
    d->r[VR_mu] = 1.0;
    d->time = 0.0;
    derivatives(d);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Data *d = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] > VR_mu)
            return refuse(d, "fmi2GetReal: no such value reference");
        value[i] = d->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Data *d = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_mu && vr[i] != VR_x0 && vr[i] != VR_x1)
            return refuse(d, "fmi2SetReal: only mu and the start values of x0, x1 can be set");
        d->r[vr[i]] = value[i];
    }
    derivatives(d);
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    (void)vr; (void)value;
    return nvr ? refuse(c, "fmi2GetInteger: the model has no Integer variables") : fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    (void)vr; (void)value;
    return nvr ? refuse(c, "fmi2SetInteger: the model has no Integer variables") : fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)vr; (void)value;
    return nvr ? refuse(c, "fmi2GetBoolean: the model has no Boolean variables") : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)vr; (void)value;
    return nvr ? refuse(c, "fmi2SetBoolean: the model has no Boolean variables") : fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)vr; (void)value;
    return nvr ? refuse(c, "fmi2GetString: the model has no String variables") : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)vr; (void)value;
    return nvr ? refuse(c, "fmi2SetString: the model has no String variables") : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Data *d = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!(communicationStepSize > 0.0))
        return refuse(d, "fmi2DoStep: the step size must be > 0");
    int n = (int)ceil(communicationStepSize / MAX_SUBSTEP);
    double h = communicationStepSize / n;
    for (int i = 0; i < n; i++) {
        derivatives(d);
        double x0 = d->r[VR_x0] + h * d->r[VR_der_x0];
        double x1 = d->r[VR_x1] + h * d->r[VR_der_x1];
        d->r[VR_x0] = x0;
        d->r[VR_x1] = x1;
    }
    derivatives(d);
    d->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    if (s != fmi2LastSuccessfulTime)
        return fmi2Error;
    *value = ((Data *)c)->time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    (void)c;
    if (s != fmi2Terminated)
        return fmi2Error;
    *value = fmi2False;
    return fmi2OK;
}
