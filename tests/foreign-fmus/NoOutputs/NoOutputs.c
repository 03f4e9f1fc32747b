/* NoOutputs: a sink with two inputs, a parameter and no outputs at all. Each step it
 * accumulates gain * u * h into `acc`, keeps the largest `temp` it was given in
 * `temp_max` and counts its steps in `n` (all three local variables). */
#include <stdlib.h>
#include <string.h>

#include "../fmi2_min.h"
#include "../fmi2_stubs.h"

#define GUID "{2b7f0d4c-93e1-4f6a-a8c5-0e9d7b3f1a26}"

enum { VR_u = 1, VR_temp = 2, VR_gain = 3, VR_acc = 4, VR_temp_max = 5, VR_n = 6 };

typedef struct {
    const fmi2CallbackFunctions *cb;
    double u, temp, gain, acc, temp_max, time;
    int n;
} Sink;

static double *real(Sink *s, fmi2ValueReference vr) {
    switch (vr) {
    case VR_u: return &s->u;
    case VR_temp: return &s->temp;
    case VR_gain: return &s->gain;
    case VR_acc: return &s->acc;
    case VR_temp_max: return &s->temp_max;
    default: return NULL;
    }
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)c; (void)loggingOn; (void)nCategories; (void)categories;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)instanceName; (void)fmuResourceLocation; (void)visible; (void)loggingOn;
    if (!functions || fmuType != fmi2CoSimulation || !fmuGUID || strcmp(fmuGUID, GUID) != 0)
        return NULL;
    Sink *s = calloc(1, sizeof(Sink)); /* canNotUseMemoryManagementFunctions="true" */
    if (!s)
        return NULL;
    s->cb = functions;
    s->u = 0.0;
    s->temp = 20.0;
    s->gain = 1.5;
    return s;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((Sink *)c)->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Sink *s = c;
    s->acc = 0.0;
    s->temp_max = s->temp;
    s->n = 0;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    for (size_t i = 0; i < nvr; i++) {
        double *p = real(c, vr[i]);
        if (!p)
            return fmi2Error;
        value[i] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_u && vr[i] != VR_temp && vr[i] != VR_gain)
            return fmi2Error;
        *real(c, vr[i]) = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_n)
            return fmi2Error;
        value[i] = ((Sink *)c)->n;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    (void)c; (void)vr; (void)value;
    return nvr ? fmi2Error : fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    (void)c; (void)vr; (void)value;
    return nvr ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    (void)c; (void)vr; (void)value;
    return nvr ? fmi2Error : fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    (void)c; (void)vr; (void)value;
    return nvr ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    (void)c; (void)vr; (void)value;
    return nvr ? fmi2Error : fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Sink *s = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    s->acc += s->gain * s->u * communicationStepSize;
    if (s->temp > s->temp_max)
        s->temp_max = s->temp;
    s->n++;
    s->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    if (kind != fmi2LastSuccessfulTime)
        return fmi2Error;
    *value = ((Sink *)c)->time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind kind,
                                fmi2Boolean *value) {
    (void)c;
    if (kind != fmi2Terminated)
        return fmi2Error;
    *value = fmi2False;
    return fmi2OK;
}
