/* The Van der Pol oscillator as a Co-Simulation FMU whose modelDescription.xml is
 * written the way OpenModelica writes one (modelName with spaces, modelIdentifier
 * VanDerPol, per-type value references from 0, error messages passed to the logger as
 * the argument of "%s"):
 *
 *   der(x0) = x1,   der(x1) = mu (1 - x0^2) x1 - x0
 *
 * integrated by forward Euler with ceil(h / 1e-3) equal substeps per communication
 * step h. */
#include <math.h>

#include "fmi2_common.h"

#define MAX_SUBSTEP 1e-3

enum { VR_x0 = 0, VR_x1 = 1, VR_der_x0 = 2, VR_der_x1 = 3, VR_mu = 4 };

typedef struct {
    Instance base;
    double r[5]; /* by value reference */
} Data;

static const Variable variables[] = {
    VARIABLE(VR_x0, REAL, Data, r[VR_x0], SETTABLE),
    VARIABLE(VR_x1, REAL, Data, r[VR_x1], SETTABLE),
    VARIABLE(VR_der_x0, REAL, Data, r[VR_der_x0], READ_ONLY),
    VARIABLE(VR_der_x1, REAL, Data, r[VR_der_x1], READ_ONLY),
    VARIABLE(VR_mu, REAL, Data, r[VR_mu], SETTABLE),
};

/* Kept current after every change of x0, x1 or mu, so a get reads them as they are. */
static void derivatives(Instance *inst) {
    Data *d = (Data *)inst;
    d->r[VR_der_x0] = d->r[VR_x1];
    d->r[VR_der_x1] = d->r[VR_mu] * (1.0 - d->r[VR_x0] * d->r[VR_x0]) * d->r[VR_x1] - d->r[VR_x0];
}

static void start(Instance *inst) {
    Data *d = (Data *)inst;
    d->r[VR_x0] = 2.0;
    d->r[VR_x1] = 0.0;
    d->r[VR_mu] = 1.0;
    derivatives(inst);
}

/* fmi2Reset: the start values again, and the clock back at 0. */
static fmi2Status reset(Instance *inst) {
    start(inst);
    inst->time = 0.0;
    return fmi2OK;
}

static fmi2Status step(Instance *inst, fmi2Real point, fmi2Real communicationStepSize) {
    Data *d = (Data *)inst;
    (void)point;
    if (!(communicationStepSize > 0.0)) {
        log_error(inst, "fmi2DoStep: the step size must be > 0");
        return fmi2Error;
    }
    int n = (int)ceil(communicationStepSize / MAX_SUBSTEP);
    double h = communicationStepSize / n;
    for (int i = 0; i < n; i++) {
        derivatives(inst);
        double x0 = d->r[VR_x0] + h * d->r[VR_der_x0];
        double x1 = d->r[VR_x1] + h * d->r[VR_der_x1];
        d->r[VR_x0] = x0;
        d->r[VR_x1] = x1;
    }
    derivatives(inst);
    return fmi2OK;
}

const Fmu FMU = {
    .guid = "{8c4e810f-3df3-4a00-8276-176fa3c9f9e0}",
    .size = sizeof(Data),
    .messageAsArgument = 1,
    .variables = variables,
    .nvariables = sizeof variables / sizeof variables[0],
    .refusals = {
        [GET] = {
            [REAL] = "fmi2GetReal: no such value reference",
            [INTEGER] = "fmi2GetInteger: the model has no Integer variables",
            [BOOLEAN] = "fmi2GetBoolean: the model has no Boolean variables",
            [STRING] = "fmi2GetString: the model has no String variables",
        },
        [SET] = {
            [REAL] = "fmi2SetReal: only mu and the start values of x0, x1 can be set",
            [INTEGER] = "fmi2SetInteger: the model has no Integer variables",
            [BOOLEAN] = "fmi2SetBoolean: the model has no Boolean variables",
            [STRING] = "fmi2SetString: the model has no String variables",
        },
    },
    .instantiate = start,
    .exitInitialization = derivatives,
    .reset = reset,
    .changed = derivatives,
    .step = step,
};
