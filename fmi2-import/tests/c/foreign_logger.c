/*
 * A tiny FMI 2.0 Co-Simulation FMU that misuses its logger the way real FMUs do, for
 * the importer's tests. fmi2-import/tests/foreign_fmu.rs compiles it with
 * `cc -shared -fPIC -O1 -I tests/foreign-fmus`, together with
 * tests/foreign-fmus/fmi2_stubs.c: it shares the FMI 2.0 types (fmi2_min.h) and the
 * functions every test FMU answers alike (fmi2_stubs.c) with the foreign FMUs there.
 *
 * Variables: 0 k (parameter), 1 y = k * time (output); String 10 returns NULL, 11 a
 * garbage pointer, 12 "hello", 13 a pointer into a PROT_NONE page.
 *
 * fmi2Instantiate (always) and fmi2DoStep (with loggingOn) log with: the
 * componentEnvironment they were given, (void*)1, (void*)2, NULL; a NULL, a garbage and
 * another instanceName; a NULL and a garbage category; a garbage, a PROT_NONE, a NULL
 * message and one that runs into the PROT_NONE page without a NUL. fmi2FreeInstance and
 * fmi2Reset log with (void*)2 and (void*)1. fmi2Instantiate with the GUID "refuse" logs
 * with (void*)1 and returns NULL.
 */
#include <stdio.h>
#include <string.h>
#include <sys/mman.h>
#include <unistd.h>

#include "fmi2_min.h"

typedef struct {
    fmi2CallbackLogger logger;
    void (*freeMemory)(void *);
    fmi2ComponentEnvironment env;
    char name[64];
    int logging_on;
    double k, time, y;
    char *pages; /* two pages: the first readable, the second PROT_NONE */
    size_t page;
} Model;

#define GARBAGE ((const char *)1)

static const char *guard(Model *m) { return m->pages + m->page; }

/* Ends with "xxxxxxxx" right before the guard page, no NUL. */
static const char *unterminated(Model *m) { return m->pages + m->page - 8; }

static void misuse_logger(Model *m, const char *phase) {
    char line[128];
    fmi2CallbackLogger log = m->logger;
    fmi2ComponentEnvironment env = m->env;
#define LINE(what) (snprintf(line, sizeof line, "%s: %s", phase, what), line)
    log(env, m->name, fmi2OK, "logAll", LINE("own environment"));
    log((void *)1, m->name, fmi2OK, "logAll", LINE("foreign environment 1"));
    log((void *)2, m->name, fmi2Warning, "logAll", LINE("foreign environment 2"));
    log(NULL, m->name, fmi2OK, "logAll", LINE("null environment"));
    log(env, NULL, fmi2OK, "logAll", LINE("null instanceName"));
    log(env, GARBAGE, fmi2OK, "logAll", LINE("garbage instanceName"));
    log(env, "someone else", fmi2OK, "logAll", LINE("another instanceName"));
    log(env, m->name, fmi2OK, NULL, LINE("null category"));
    log(env, m->name, fmi2OK, GARBAGE, LINE("garbage category"));
    log(env, m->name, fmi2Error, "logAll", GARBAGE);
    log(env, m->name, fmi2Error, "logAll", guard(m));
    log(env, m->name, fmi2Error, "logAll", NULL);
    log(env, m->name, fmi2Error, "logAll", unterminated(m));
#undef LINE
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                               const fmi2String categories[]) {
    (void)n;
    (void)categories;
    ((Model *)c)->logging_on = on;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                              fmi2String resources, const fmi2CallbackFunctions *cb,
                              fmi2Boolean visible, fmi2Boolean logging_on) {
    (void)type;
    (void)resources;
    (void)visible;
    if (guid && strcmp(guid, "refuse") == 0) {
        cb->logger((void *)1, name, fmi2Error, "logStatusError", "instantiate: refused");
        return NULL;
    }
    Model *m = cb->allocateMemory(1, sizeof(Model));
    if (!m)
        return NULL;
    m->logger = cb->logger;
    m->freeMemory = cb->freeMemory;
    m->env = cb->componentEnvironment;
    snprintf(m->name, sizeof m->name, "%s", name ? name : "");
    m->logging_on = logging_on;
    m->k = 1.0;
    m->page = (size_t)sysconf(_SC_PAGESIZE);
    m->pages = mmap(NULL, 2 * m->page, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS,
                    -1, 0);
    if (m->pages == MAP_FAILED || mprotect(m->pages + m->page, m->page, PROT_NONE) != 0) {
        cb->freeMemory(m);
        return NULL;
    }
    memset(m->pages + m->page - 8, 'x', 8);
    misuse_logger(m, "instantiate");
    return m;
}

void fmi2FreeInstance(fmi2Component c) {
    Model *m = c;
    if (!m)
        return;
    m->logger(m->env, m->name, fmi2OK, "logAll", "free: own environment");
    m->logger((void *)2, m->name, fmi2OK, "logAll", "free: foreign environment 2");
    munmap(m->pages, 2 * m->page);
    m->freeMemory(m);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolerance_defined,
                               fmi2Real tolerance, fmi2Real start, fmi2Boolean stop_defined,
                               fmi2Real stop) {
    (void)tolerance_defined;
    (void)tolerance;
    (void)stop_defined;
    (void)stop;
    ((Model *)c)->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Model *m = c;
    m->y = m->k * m->time;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    Model *m = c;
    m->logger((void *)1, m->name, fmi2OK, "logAll", "reset: foreign environment 1");
    m->time = 0.0;
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       fmi2Real value[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0)
            value[i] = m->k;
        else if (vr[i] == 1)
            value[i] = m->y;
        else
            return fmi2Error;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                       const fmi2Real value[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0)
            return fmi2Error;
        m->k = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         fmi2String value[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case 10: value[i] = NULL; break;
        case 11: value[i] = GARBAGE; break;
        case 12: value[i] = "hello"; break;
        case 13: value[i] = guard(m); break;
        default: return fmi2Error;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    Model *m = c;
    (void)no_prior;
    m->time = t + h;
    m->y = m->k * m->time;
    if (m->logging_on)
        misuse_logger(m, "step");
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, fmi2StatusKind kind, fmi2String *value) {
    (void)c;
    (void)kind;
    *value = GARBAGE;
    return fmi2OK;
}

/* The rest: not supported (fmi2_stubs.c has the FMU-state, derivative and fmi2CancelStep
 * functions). */
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Integer value[]) {
    (void)c; (void)vr; (void)n; (void)value;
    return fmi2Error;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          fmi2Boolean value[]) {
    (void)c; (void)vr; (void)n; (void)value;
    return fmi2Error;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    (void)c; (void)vr; (void)n; (void)value;
    return fmi2Error;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    (void)c; (void)vr; (void)n; (void)value;
    return fmi2Error;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                         const fmi2String value[]) {
    (void)c; (void)vr; (void)n; (void)value;
    return fmi2Error;
}
fmi2Status fmi2GetStatus(fmi2Component c, fmi2StatusKind kind, fmi2Status *value) {
    (void)c; (void)kind; (void)value;
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, fmi2StatusKind kind, fmi2Real *value) {
    (void)c; (void)kind; (void)value;
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, fmi2StatusKind kind, fmi2Integer *value) {
    (void)c; (void)kind; (void)value;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, fmi2StatusKind kind, fmi2Boolean *value) {
    (void)c; (void)kind; (void)value;
    return fmi2Discard;
}
