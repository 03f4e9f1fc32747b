/* ForeignLogger: an FMU that misuses its logger the way some exporters do, to test that
 * an importer's logger trusts nothing it is handed:
 *
 *  - every call passes (void*)1 as componentEnvironment instead of the environment the
 *    importer gave in fmi2Instantiate, and NULL as instanceName;
 *  - fmi2ExitInitializationMode passes a NULL category, and, while the parameter
 *    `garbage` is true (its default), a garbage message pointer, (const char*)1;
 *  - fmi2DoStep passes a printf format with an argument.
 *
 * It logs whether or not logging is on. Its outputs are y = k * time (time being the
 * end of the last step) and the number of steps taken. Real, Integer and Boolean
 * variables each number their value references from 0. */
#include <stdlib.h>
#include <string.h>

#include "../fmi2_min.h"
#include "../fmi2_stubs.h"

#define GUID "{f0e1d2c3-b4a5-4968-8776-5a4b3c2d1e0f}"
#define NOT_MY_ENVIRONMENT ((fmi2ComponentEnvironment)1)
#define GARBAGE_MESSAGE ((fmi2String)1)

/* Real */
enum { VR_y = 0, VR_k = 1 };
/* Integer */
enum { VR_steps = 0 };
/* Boolean */
enum { VR_garbage = 0 };

typedef struct {
    fmi2CallbackLogger logger;
    fmi2CallbackFreeMemory freeMemory;
    double k, time;
    int steps, garbage;
} Instance;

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
    Instance *s = functions->allocateMemory(1, sizeof(Instance));
    if (!s)
        return NULL;
    s->logger = functions->logger;
    s->freeMemory = functions->freeMemory;
    s->k = 2.0;
    s->garbage = fmi2True;
    if (s->logger)
        s->logger(NOT_MY_ENVIRONMENT, NULL, fmi2OK, "logEvents",
                  "ForeignLogger instantiated (environment 1, no instance name)");
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *s = c;
    if (s)
        s->freeMemory(s);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    ((Instance *)c)->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Instance *s = c;
    if (s->logger) {
        s->logger(NOT_MY_ENVIRONMENT, NULL, fmi2OK, NULL,
                  "ForeignLogger initialized (no category)");
        if (s->garbage)
            s->logger(NOT_MY_ENVIRONMENT, NULL, fmi2Warning, "logEvents", GARBAGE_MESSAGE);
    }
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == VR_y)
            value[i] = s->k * s->time;
        else if (vr[i] == VR_k)
            value[i] = s->k;
        else
            return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_k)
            return fmi2Error;
        s->k = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_steps)
            return fmi2Error;
        value[i] = s->steps;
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
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_garbage)
            return fmi2Error;
        value[i] = s->garbage;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    Instance *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_garbage)
            return fmi2Error;
        s->garbage = value[i] != fmi2False;
    }
    return fmi2OK;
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
    Instance *s = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    s->steps++;
    s->time = currentCommunicationPoint + communicationStepSize;
    if (s->logger)
        s->logger(NOT_MY_ENVIRONMENT, NULL, fmi2OK, "logEvents", "ForeignLogger step %d",
                  s->steps);
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    if (kind != fmi2LastSuccessfulTime)
        return fmi2Error;
    *value = ((Instance *)c)->time;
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
