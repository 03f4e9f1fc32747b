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
#include "fmi2_common.h"

#define NOT_MY_ENVIRONMENT ((fmi2ComponentEnvironment)1)
#define GARBAGE_MESSAGE ((fmi2String)1)

/* Real */
enum { VR_y = 0, VR_k = 1 };
/* Integer */
enum { VR_steps = 0 };
/* Boolean */
enum { VR_garbage = 0 };

typedef struct {
    Instance base;
    double y, k;
    int steps, garbage;
} Misuser;

static const Variable variables[] = {
    VARIABLE(VR_y, REAL, Misuser, y, READ_ONLY),
    VARIABLE(VR_k, REAL, Misuser, k, SETTABLE),
    VARIABLE(VR_steps, INTEGER, Misuser, steps, READ_ONLY),
    VARIABLE(VR_garbage, BOOLEAN, Misuser, garbage, SETTABLE),
};

static void start(Instance *inst) {
    Misuser *s = (Misuser *)inst;
    s->k = 2.0;
    s->garbage = fmi2True;
    if (inst->logger)
        inst->logger(NOT_MY_ENVIRONMENT, NULL, fmi2OK, "logEvents",
                     "ForeignLogger instantiated (environment 1, no instance name)");
}

static void initialize(Instance *inst) {
    Misuser *s = (Misuser *)inst;
    if (inst->logger) {
        inst->logger(NOT_MY_ENVIRONMENT, NULL, fmi2OK, NULL,
                     "ForeignLogger initialized (no category)");
        if (s->garbage)
            inst->logger(NOT_MY_ENVIRONMENT, NULL, fmi2Warning, "logEvents", GARBAGE_MESSAGE);
    }
}

static void calculate(Instance *inst) {
    Misuser *s = (Misuser *)inst;
    s->y = s->k * inst->time;
}

static fmi2Status step(Instance *inst, fmi2Real point, fmi2Real h) {
    Misuser *s = (Misuser *)inst;
    (void)point; (void)h;
    s->steps++;
    if (inst->logger)
        inst->logger(NOT_MY_ENVIRONMENT, NULL, fmi2OK, "logEvents", "ForeignLogger step %d",
                     s->steps);
    return fmi2OK;
}

/* Its refusals are silent: it only ever logs the misuse above. */
const Fmu FMU = {
    .guid = "{f0e1d2c3-b4a5-4968-8776-5a4b3c2d1e0f}",
    .size = sizeof(Misuser),
    .variables = variables,
    .nvariables = sizeof variables / sizeof variables[0],
    .instantiate = start,
    .exitInitialization = initialize,
    .calculate = calculate,
    .step = step,
};
