/* TolerancePrinter: shows what fmi2SetupExperiment and fmi2DoStep received. Its outputs
 * are the tolerance (0 when toleranceDefined is false) and toleranceDefined, the start
 * time, the stop time (0 when undefined), and the communication point and step size of
 * the last fmi2DoStep (0 before the first). */
#include <stdlib.h>
#include <string.h>

#include "../fmi2_min.h"
#include "../fmi2_stubs.h"

#define GUID "{d41d8cd9-8f00-3204-a980-0998ecf8427e}"

/* Real */
enum { VR_tolerance = 0, VR_startTime, VR_stopTime, VR_lastPoint, VR_lastStep, NREAL };
/* Boolean */
enum { VR_toleranceDefined = 0, VR_stopTimeDefined = 1 };

typedef struct {
    const fmi2CallbackFunctions *cb;
    double r[NREAL];
    int toleranceDefined, stopTimeDefined;
} Printer;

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
    Printer *p = functions->allocateMemory(1, sizeof(Printer));
    if (p)
        p->cb = functions;
    return p;
}

void fmi2FreeInstance(fmi2Component c) {
    Printer *p = c;
    if (p)
        p->cb->freeMemory(p);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Printer *p = c;
    p->toleranceDefined = toleranceDefined != fmi2False;
    p->r[VR_tolerance] = toleranceDefined ? tolerance : 0.0;
    p->r[VR_startTime] = startTime;
    p->stopTimeDefined = stopTimeDefined != fmi2False;
    p->r[VR_stopTime] = stopTimeDefined ? stopTime : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2ExitInitializationMode(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Printer *p = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= NREAL)
            return fmi2Error;
        value[i] = p->r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    Printer *p = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == VR_toleranceDefined)
            value[i] = p->toleranceDefined;
        else if (vr[i] == VR_stopTimeDefined)
            value[i] = p->stopTimeDefined;
        else
            return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    (void)c; (void)vr; (void)value;
    return nvr ? fmi2Error : fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    (void)c; (void)vr; (void)value;
    return nvr ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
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
    Printer *p = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    p->r[VR_lastPoint] = currentCommunicationPoint;
    p->r[VR_lastStep] = communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    Printer *p = c;
    if (kind != fmi2LastSuccessfulTime)
        return fmi2Error;
    *value = p->r[VR_lastPoint] + p->r[VR_lastStep];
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
