/* Oscillator3: a small FMI 3.0 Co-Simulation FMU written by hand in C for the test suite
 * (not by this project's export layer), in the manner of the Modelica Association's
 * Reference FMUs: one struct per instance, a state machine of its own, every one of the
 * 75 functions defined (the ones it does not support return fmi3Error).
 *
 * x'' = -k x - c x' + u, integrated with 10 substeps per communication step, semi-implicit
 * (integrator = 1) or explicit (2) Euler. Float64, Int32, Int64 (the enumeration),
 * Boolean and String variables, and one Float32 output.
 */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* The FMI 3.0 types this FMU uses (FMI 3.0, section 2.2.2). */
typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef void *fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef double fmi3Float64;
typedef float fmi3Float32;
typedef int32_t fmi3Int32;
typedef int64_t fmi3Int64;
typedef bool fmi3Boolean;
typedef char fmi3Char;
typedef const fmi3Char *fmi3String;
typedef uint8_t fmi3Byte;
typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String,
                                       fmi3String);

#define EXPORT __attribute__((visibility("default")))
#define TOKEN "{5c6a1e0e-3b5f-4d8e-9f1a-0d1e2f3a4b5c}"

enum { INSTANTIATED, INITIALIZATION, STEP, TERMINATED };

typedef struct {
    /* What an FMU state copies: everything below `env`. */
    double k, c, x0, u, x, v, time;
    int32_t steps;
    int64_t integrator;
    char label[64];
    int mode;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
} Osc;

#define STATE_BYTES offsetof(Osc, env)

static void say(Osc *o, fmi3Status s, const char *category, const char *message) {
    if (o->log) o->log(o->env, s, category, message);
}

static fmi3Status fail(Osc *o, const char *message) {
    say(o, fmi3Error, "logStatusError", message);
    return fmi3Error;
}

EXPORT const char *fmi3GetVersion(void) { return "3.0"; }

EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance i, fmi3Boolean on, size_t n,
                                      const fmi3String c[]) {
    (void)i; (void)on; (void)n; (void)c;
    return fmi3OK;
}

EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean eventMode, fmi3Boolean earlyReturn,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, void *intermediate) {
    (void)name; (void)resources; (void)visible; (void)logging; (void)eventMode;
    (void)earlyReturn; (void)required; (void)nRequired; (void)intermediate;
    if (!token || strcmp(token, TOKEN) != 0) {
        if (log) log(env, fmi3Error, "logStatusError", "wrong instantiationToken");
        return NULL;
    }
    Osc *o = calloc(1, sizeof(Osc));
    if (!o) return NULL;
    o->k = 4e6; o->c = 200; o->x0 = 1e-3; o->x = 1e-3; o->integrator = 1;
    strcpy(o->label, "osc");
    o->env = env; o->log = log; o->mode = INSTANTIATED;
    return o;
}

EXPORT fmi3Instance fmi3InstantiateModelExchange(fmi3String a, fmi3String b, fmi3String c,
                                                 fmi3Boolean d, fmi3Boolean e,
                                                 fmi3InstanceEnvironment f, void *g) {
    (void)a; (void)b; (void)c; (void)d; (void)e; (void)f; (void)g;
    return NULL;
}

EXPORT fmi3Instance fmi3InstantiateScheduledExecution(fmi3String a, fmi3String b,
                                                      fmi3String c, fmi3Boolean d,
                                                      fmi3Boolean e, fmi3InstanceEnvironment f,
                                                      void *g, void *h, void *i, void *j) {
    (void)a; (void)b; (void)c; (void)d; (void)e; (void)f; (void)g; (void)h; (void)i; (void)j;
    return NULL;
}

EXPORT void fmi3FreeInstance(fmi3Instance i) { free(i); }

EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance i, fmi3Boolean tolDefined,
                                              fmi3Float64 tol, fmi3Float64 start,
                                              fmi3Boolean stopDefined, fmi3Float64 stop) {
    Osc *o = i;
    (void)tolDefined; (void)tol; (void)stopDefined; (void)stop;
    if (o->mode != INSTANTIATED) return fail(o, "fmi3EnterInitializationMode: wrong state");
    o->time = start;
    o->mode = INITIALIZATION;
    return fmi3OK;
}

EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance i) {
    Osc *o = i;
    if (o->mode != INITIALIZATION) return fail(o, "fmi3ExitInitializationMode: wrong state");
    o->x = o->x0;
    o->mode = STEP;
    return fmi3OK;
}

EXPORT fmi3Status fmi3Terminate(fmi3Instance i) { ((Osc *)i)->mode = TERMINATED; return fmi3OK; }

EXPORT fmi3Status fmi3Reset(fmi3Instance i) {
    Osc *o = i;
    fmi3InstanceEnvironment env = o->env;
    fmi3LogMessageCallback log = o->log;
    memset(o, 0, sizeof(Osc));
    o->k = 4e6; o->c = 200; o->x0 = 1e-3; o->x = 1e-3; o->integrator = 1;
    strcpy(o->label, "osc");
    o->env = env; o->log = log; o->mode = INSTANTIATED;
    return fmi3OK;
}

static double *float64_of(Osc *o, fmi3ValueReference vr) {
    switch (vr) {
    case 0: return &o->time;
    case 1: return &o->k;
    case 2: return &o->c;
    case 3: return &o->x0;
    case 4: return &o->u;
    case 6: return &o->x;
    case 7: return &o->v;
    default: return NULL;
    }
}

EXPORT fmi3Status fmi3GetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                 fmi3Float64 v[], size_t nv) {
    Osc *o = i;
    if (n != nv) return fail(o, "fmi3GetFloat64: scalars only");
    for (size_t j = 0; j < n; j++) {
        double *p = float64_of(o, vr[j]);
        if (!p) return fail(o, "fmi3GetFloat64: no Float64 variable with this value reference");
        v[j] = *p;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetFloat64(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                 const fmi3Float64 v[], size_t nv) {
    Osc *o = i;
    if (n != nv) return fail(o, "fmi3SetFloat64: scalars only");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] == 0 || vr[j] == 6 || vr[j] == 7)
            return fail(o, "fmi3SetFloat64: time and the outputs cannot be set");
        if ((vr[j] == 1 || vr[j] == 3) && o->mode == STEP)
            return fail(o, "fmi3SetFloat64: k and x0 are fixed");
        double *p = float64_of(o, vr[j]);
        if (!p) return fail(o, "fmi3SetFloat64: no Float64 variable with this value reference");
        *p = v[j];
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetFloat32(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                 fmi3Float32 v[], size_t nv) {
    Osc *o = i;
    if (n != nv) return fail(o, "fmi3GetFloat32: scalars only");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] != 11) return fail(o, "fmi3GetFloat32: no Float32 variable");
        v[j] = (float)o->x;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetInt32(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                               fmi3Int32 v[], size_t nv) {
    Osc *o = i;
    if (n != nv) return fail(o, "fmi3GetInt32: scalars only");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] != 8) return fail(o, "fmi3GetInt32: no Int32 variable");
        v[j] = o->steps;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                               fmi3Int64 v[], size_t nv) {
    Osc *o = i;
    if (n != nv) return fail(o, "fmi3GetInt64: scalars only");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] != 5) return fail(o, "fmi3GetInt64: no Int64 variable");
        v[j] = o->integrator;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetInt64(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                               const fmi3Int64 v[], size_t nv) {
    Osc *o = i;
    if (n != nv) return fail(o, "fmi3SetInt64: scalars only");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] != 5) return fail(o, "fmi3SetInt64: no Int64 variable");
        if (v[j] != 1 && v[j] != 2) return fail(o, "fmi3SetInt64: integrator is 1 or 2");
        if (o->mode == STEP) return fail(o, "fmi3SetInt64: integrator is fixed");
        o->integrator = v[j];
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetBoolean(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                 fmi3Boolean v[], size_t nv) {
    Osc *o = i;
    if (n != nv) return fail(o, "fmi3GetBoolean: scalars only");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] != 9) return fail(o, "fmi3GetBoolean: no Boolean variable");
        v[j] = o->x > 0;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetString(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                fmi3String v[], size_t nv) {
    Osc *o = i;
    if (n != nv) return fail(o, "fmi3GetString: scalars only");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] != 10) return fail(o, "fmi3GetString: no String variable");
        v[j] = o->label;
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3SetString(fmi3Instance i, const fmi3ValueReference vr[], size_t n,
                                const fmi3String v[], size_t nv) {
    Osc *o = i;
    if (n != nv) return fail(o, "fmi3SetString: scalars only");
    for (size_t j = 0; j < n; j++) {
        if (vr[j] != 10) return fail(o, "fmi3SetString: no String variable");
        snprintf(o->label, sizeof o->label, "%s", v[j] ? v[j] : "");
    }
    return fmi3OK;
}

EXPORT fmi3Status fmi3DoStep(fmi3Instance i, fmi3Float64 t, fmi3Float64 h,
                             fmi3Boolean noSetPrior, fmi3Boolean *event,
                             fmi3Boolean *terminate, fmi3Boolean *early, fmi3Float64 *last) {
    Osc *o = i;
    (void)noSetPrior;
    if (o->mode != STEP) return fail(o, "fmi3DoStep: not in Step Mode");
    double dt = h / 10;
    for (int s = 0; s < 10; s++) {
        double a = -o->k * o->x - o->c * o->v + o->u;
        if (o->integrator == 1) {
            o->v += dt * a;
            o->x += dt * o->v;
        } else {
            o->x += dt * o->v;
            o->v += dt * a;
        }
    }
    o->time = t + h;
    o->steps++;
    *event = false;
    *terminate = false;
    *early = false;
    *last = o->time;
    return fmi3OK;
}

/* FMU states: a copy of the struct's values. */
EXPORT fmi3Status fmi3GetFMUState(fmi3Instance i, fmi3FMUState *s) {
    if (!*s) *s = malloc(STATE_BYTES);
    if (!*s) return fmi3Error;
    memcpy(*s, i, STATE_BYTES);
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetFMUState(fmi3Instance i, fmi3FMUState s) {
    memcpy(i, s, STATE_BYTES);
    return fmi3OK;
}
EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance i, fmi3FMUState *s) {
    (void)i;
    free(*s);
    *s = NULL;
    return fmi3OK;
}
EXPORT fmi3Status fmi3SerializedFMUStateSize(fmi3Instance i, fmi3FMUState s, size_t *n) {
    (void)i; (void)s;
    *n = STATE_BYTES;
    return fmi3OK;
}
EXPORT fmi3Status fmi3SerializeFMUState(fmi3Instance i, fmi3FMUState s, fmi3Byte b[], size_t n) {
    if (n < STATE_BYTES) return fail(i, "fmi3SerializeFMUState: buffer too small");
    memcpy(b, s, STATE_BYTES);
    return fmi3OK;
}
EXPORT fmi3Status fmi3DeserializeFMUState(fmi3Instance i, const fmi3Byte b[], size_t n,
                                          fmi3FMUState *s) {
    if (n != STATE_BYTES) return fail(i, "fmi3DeserializeFMUState: wrong size");
    if (!*s) *s = malloc(STATE_BYTES);
    if (!*s) return fmi3Error;
    memcpy(*s, b, STATE_BYTES);
    return fmi3OK;
}

/* Everything this FMU does not do: fmi3Error, whatever the arguments. */
#define UNSUPPORTED(name) \
    EXPORT fmi3Status name() { return fmi3Error; }

UNSUPPORTED(fmi3EnterEventMode)
UNSUPPORTED(fmi3GetInt8) UNSUPPORTED(fmi3GetUInt8) UNSUPPORTED(fmi3GetInt16)
UNSUPPORTED(fmi3GetUInt16) UNSUPPORTED(fmi3GetUInt32) UNSUPPORTED(fmi3GetUInt64)
UNSUPPORTED(fmi3GetBinary) UNSUPPORTED(fmi3GetClock)
UNSUPPORTED(fmi3SetFloat32) UNSUPPORTED(fmi3SetInt8) UNSUPPORTED(fmi3SetUInt8)
UNSUPPORTED(fmi3SetInt16) UNSUPPORTED(fmi3SetUInt16) UNSUPPORTED(fmi3SetInt32)
UNSUPPORTED(fmi3SetUInt32) UNSUPPORTED(fmi3SetUInt64) UNSUPPORTED(fmi3SetBoolean)
UNSUPPORTED(fmi3SetBinary) UNSUPPORTED(fmi3SetClock)
UNSUPPORTED(fmi3GetNumberOfVariableDependencies) UNSUPPORTED(fmi3GetVariableDependencies)
UNSUPPORTED(fmi3GetDirectionalDerivative) UNSUPPORTED(fmi3GetAdjointDerivative)
UNSUPPORTED(fmi3EnterConfigurationMode) UNSUPPORTED(fmi3ExitConfigurationMode)
UNSUPPORTED(fmi3GetIntervalDecimal) UNSUPPORTED(fmi3GetIntervalFraction)
UNSUPPORTED(fmi3GetShiftDecimal) UNSUPPORTED(fmi3GetShiftFraction)
UNSUPPORTED(fmi3SetIntervalDecimal) UNSUPPORTED(fmi3SetIntervalFraction)
UNSUPPORTED(fmi3SetShiftDecimal) UNSUPPORTED(fmi3SetShiftFraction)
UNSUPPORTED(fmi3EvaluateDiscreteStates) UNSUPPORTED(fmi3UpdateDiscreteStates)
UNSUPPORTED(fmi3EnterContinuousTimeMode) UNSUPPORTED(fmi3CompletedIntegratorStep)
UNSUPPORTED(fmi3SetTime) UNSUPPORTED(fmi3SetContinuousStates)
UNSUPPORTED(fmi3GetContinuousStateDerivatives) UNSUPPORTED(fmi3GetEventIndicators)
UNSUPPORTED(fmi3GetContinuousStates) UNSUPPORTED(fmi3GetNominalsOfContinuousStates)
UNSUPPORTED(fmi3GetNumberOfEventIndicators) UNSUPPORTED(fmi3GetNumberOfContinuousStates)
UNSUPPORTED(fmi3EnterStepMode) UNSUPPORTED(fmi3GetOutputDerivatives)
UNSUPPORTED(fmi3ActivateModelPartition)
