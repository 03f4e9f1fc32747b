/* NoOutputs: a sink with two inputs, a parameter and no outputs at all. Each step it
 * accumulates gain * u * h into `acc`, keeps the largest `temp` it was given in
 * `temp_max` and counts its steps in `n` (all three local variables). It declares
 * canNotUseMemoryManagementFunctions, so its memory comes from calloc. */
#include "fmi2_common.h"

enum { VR_u = 1, VR_temp = 2, VR_gain = 3, VR_acc = 4, VR_temp_max = 5, VR_n = 6 };

typedef struct {
    Instance base;
    double u, temp, gain, acc, temp_max;
    int n;
} Sink;

static const Variable variables[] = {
    VARIABLE(VR_u, REAL, Sink, u, SETTABLE),
    VARIABLE(VR_temp, REAL, Sink, temp, SETTABLE),
    VARIABLE(VR_gain, REAL, Sink, gain, SETTABLE),
    VARIABLE(VR_acc, REAL, Sink, acc, READ_ONLY),
    VARIABLE(VR_temp_max, REAL, Sink, temp_max, READ_ONLY),
    VARIABLE(VR_n, INTEGER, Sink, n, READ_ONLY),
};

static void start(Instance *inst) {
    Sink *s = (Sink *)inst;
    s->u = 0.0;
    s->temp = 20.0;
    s->gain = 1.5;
}

static void initialize(Instance *inst) {
    Sink *s = (Sink *)inst;
    s->acc = 0.0;
    s->temp_max = s->temp;
    s->n = 0;
}

static fmi2Status step(Instance *inst, fmi2Real point, fmi2Real h) {
    Sink *s = (Sink *)inst;
    (void)point;
    s->acc += s->gain * s->u * h;
    if (s->temp > s->temp_max)
        s->temp_max = s->temp;
    s->n++;
    return fmi2OK;
}

const Fmu FMU = {
    .guid = "{2b7f0d4c-93e1-4f6a-a8c5-0e9d7b3f1a26}",
    .size = sizeof(Sink),
    .canNotUseMemoryManagementFunctions = 1,
    .variables = variables,
    .nvariables = sizeof variables / sizeof variables[0],
    .instantiate = start,
    .exitInitialization = initialize,
    .step = step,
};
