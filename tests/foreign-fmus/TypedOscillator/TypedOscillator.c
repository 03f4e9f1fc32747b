/* TypedOscillator: a damped mass-spring oscillator whose modelDescription.xml is
 * written the way a Modelica tool writes it, with declared types, units with display
 * units, an offset unit (degC), log categories, a model structure with derivatives and
 * vendor annotations.
 *
 *   m x'' = F - (damped ? d : 0) x' - k x,   T = T_start - 273.15 + E / C,  E' = d x'^2
 *
 * integrated by classical RK4 with `substeps` equal substeps per communication step.
 * `setupTolerance` is the tolerance fmi2SetupExperiment received (0 when undefined). */
#include <stdlib.h>
#include <string.h>

#include "../fmi2_min.h"
#include "../fmi2_stubs.h"

#define GUID "{6a1c3b2e-0f4d-4c8e-9b1a-7d52e4f0c311}"

/* Value references, numbered the way Dymola numbers them. */
enum {
    VR_d = 16777216, VR_k, VR_m, VR_C, VR_T_start, VR_substeps, VR_init, VR_label,
    VR_x = 33554432, VR_v, VR_E,
    VR_F = 352321536,
    VR_damped = 436207616,
    VR_T = 905969664,
    VR_setupTolerance = 100663296,
    VR_der_x = 587202560, VR_der_v
};

typedef struct {
    const fmi2CallbackFunctions *cb;
    char *name;
    int loggingOn;
    double d, k, m, C, T_start, x, v, E, F, setupTolerance, time;
    int substeps, damped, init;
    char label[64];
} Model;

/* Modelica.Blocks.Types.Init */
enum { NoInit = 1, SteadyState, InitialState, InitialOutput };

static void log_error(Model *s, const char *message) {
    if (s->cb->logger)
        s->cb->logger(s->cb->componentEnvironment, s->name, fmi2Error, "logStatusError",
                      message);
}

static void rhs(const Model *s, const double y[3], double dy[3]) {
    double damping = s->damped ? s->d : 0.0;
    dy[0] = y[1];
    dy[1] = (s->F - damping * y[1] - s->k * y[0]) / s->m;
    dy[2] = damping * y[1] * y[1];
}

static double *real_slot(Model *s, fmi2ValueReference vr) {
    switch (vr) {
    case VR_d: return &s->d;
    case VR_k: return &s->k;
    case VR_m: return &s->m;
    case VR_C: return &s->C;
    case VR_T_start: return &s->T_start;
    case VR_x: return &s->x;
    case VR_v: return &s->v;
    case VR_F: return &s->F;
    case VR_setupTolerance: return &s->setupTolerance;
    default: return NULL;
    }
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    (void)nCategories; (void)categories;
    ((Model *)c)->loggingOn = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation; (void)visible;
    if (!functions || !instanceName || fmuType != fmi2CoSimulation || !fmuGUID ||
        strcmp(fmuGUID, GUID) != 0)
        return NULL;
    Model *s = functions->allocateMemory ? functions->allocateMemory(1, sizeof(Model))
                                         : calloc(1, sizeof(Model));
    if (!s)
        return NULL;
    memset(s, 0, sizeof *s);
    s->cb = functions;
    size_t n = strlen(instanceName) + 1;
    s->name = functions->allocateMemory ? functions->allocateMemory(n, 1) : calloc(n, 1);
    if (s->name)
        memcpy(s->name, instanceName, n);
    s->loggingOn = loggingOn;
    s->d = 0.4;
    s->k = 10.0;
    s->m = 0.5;
    s->C = 2.0;
    s->T_start = 293.15;
    s->substeps = 10;
    s->x = 0.1;
    s->v = 0.0;
    s->F = 0.5;
    s->damped = 1;
    s->init = InitialState;
    strcpy(s->label, "spring 1");
    return s;
}

void fmi2FreeInstance(fmi2Component c) {
    Model *s = c;
    if (!s)
        return;
    void (*release)(void *) = s->cb->freeMemory ? s->cb->freeMemory : free;
    release(s->name);
    release(s);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined,
                               fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Model *s = c;
    (void)stopTimeDefined; (void)stopTime;
    s->setupTolerance = toleranceDefined ? tolerance : 0.0;
    s->time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Model *s = c;
    if (!(s->m > 0.0)) {
        log_error(s, "The parameter m must be > 0.");
        return fmi2Error;
    }
    if (s->init != SteadyState && s->init != InitialState) {
        log_error(s, "The parameter init must be Init.SteadyState or Init.InitialState.");
        return fmi2Error;
    }
    if (s->substeps < 1 || s->substeps > 1000) {
        log_error(s, "The parameter substeps must be in 1..1000.");
        return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Model *s = c;
    s->E = 0.0;
    if (s->init == SteadyState) {
        s->x = s->F / s->k;
        s->v = 0.0;
    }
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       fmi2Real value[]) {
    Model *s = c;
    for (size_t i = 0; i < nvr; i++) {
        double y[3] = {s->x, s->v, s->E}, dy[3];
        switch (vr[i]) {
        case VR_T: value[i] = s->T_start - 273.15 + s->E / s->C; break;
        case VR_der_x: rhs(s, y, dy); value[i] = dy[0]; break;
        case VR_der_v: rhs(s, y, dy); value[i] = dy[1]; break;
        default: {
            double *p = real_slot(s, vr[i]);
            if (!p) {
                log_error(s, "fmi2GetReal: unknown value reference.");
                return fmi2Error;
            }
            value[i] = *p;
        }
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                       const fmi2Real value[]) {
    Model *s = c;
    for (size_t i = 0; i < nvr; i++) {
        double *p = real_slot(s, vr[i]);
        if (!p || vr[i] == VR_setupTolerance) {
            log_error(s, "fmi2SetReal: unknown or read-only value reference.");
            return fmi2Error;
        }
        *p = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Integer value[]) {
    Model *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == VR_substeps)
            value[i] = s->substeps;
        else if (vr[i] == VR_init)
            value[i] = s->init;
        else {
            log_error(s, "fmi2GetInteger: unknown value reference.");
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Integer value[]) {
    Model *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == VR_substeps)
            s->substeps = value[i];
        else if (vr[i] == VR_init)
            s->init = value[i];
        else {
            log_error(s, "fmi2SetInteger: unknown value reference.");
            return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          fmi2Boolean value[]) {
    Model *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_damped) {
            log_error(s, "fmi2GetBoolean: unknown value reference.");
            return fmi2Error;
        }
        value[i] = s->damped;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                          const fmi2Boolean value[]) {
    Model *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_damped) {
            log_error(s, "fmi2SetBoolean: unknown value reference.");
            return fmi2Error;
        }
        s->damped = value[i] != fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         fmi2String value[]) {
    Model *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_label) {
            log_error(s, "fmi2GetString: unknown value reference.");
            return fmi2Error;
        }
        value[i] = s->label;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                         const fmi2String value[]) {
    Model *s = c;
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_label || !value[i] || strlen(value[i]) >= sizeof s->label) {
            log_error(s, "fmi2SetString: unknown value reference or a label of 64 bytes or more.");
            return fmi2Error;
        }
        strcpy(s->label, value[i]);
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Model *s = c;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!(communicationStepSize > 0.0)) {
        log_error(s, "fmi2DoStep: the communication step size must be > 0.");
        return fmi2Error;
    }
    double h = communicationStepSize / s->substeps;
    double y[3] = {s->x, s->v, s->E};
    for (int n = 0; n < s->substeps; n++) {
        double k1[3], k2[3], k3[3], k4[3], t[3];
        rhs(s, y, k1);
        for (int i = 0; i < 3; i++) t[i] = y[i] + 0.5 * h * k1[i];
        rhs(s, t, k2);
        for (int i = 0; i < 3; i++) t[i] = y[i] + 0.5 * h * k2[i];
        rhs(s, t, k3);
        for (int i = 0; i < 3; i++) t[i] = y[i] + h * k3[i];
        rhs(s, t, k4);
        for (int i = 0; i < 3; i++)
            y[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    s->x = y[0];
    s->v = y[1];
    s->E = y[2];
    s->time = currentCommunicationPoint + communicationStepSize;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind kind, fmi2Real *value) {
    if (kind != fmi2LastSuccessfulTime)
        return fmi2Error;
    *value = ((Model *)c)->time;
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
