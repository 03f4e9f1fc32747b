/* TypedOscillator: a damped mass-spring oscillator whose modelDescription.xml is
 * written the way a Modelica tool writes it, with declared types, units with display
 * units, an offset unit (degC), log categories, a model structure with derivatives and
 * vendor annotations.
 *
 *   m x'' = F - (damped ? d : 0) x' - k x,   T = T_start - 273.15 + E / C,  E' = d x'^2
 *
 * integrated by classical RK4 with `substeps` equal substeps per communication step.
 * `setupTolerance` is the tolerance fmi2SetupExperiment received (0 when undefined). */
#include <string.h>

#include "fmi2_common.h"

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
    Instance base;
    double d, k, m, C, T_start, x, v, E, F;
    double T, der_x, der_v; /* calculated before every get */
    int substeps, damped, init;
    char label[64];
} Model;

/* Modelica.Blocks.Types.Init */
enum { NoInit = 1, SteadyState, InitialState, InitialOutput };

static const Variable variables[] = {
    VARIABLE(VR_d, REAL, Model, d, SETTABLE),
    VARIABLE(VR_k, REAL, Model, k, SETTABLE),
    VARIABLE(VR_m, REAL, Model, m, SETTABLE),
    VARIABLE(VR_C, REAL, Model, C, SETTABLE),
    VARIABLE(VR_T_start, REAL, Model, T_start, SETTABLE),
    VARIABLE(VR_x, REAL, Model, x, SETTABLE),
    VARIABLE(VR_v, REAL, Model, v, SETTABLE),
    VARIABLE(VR_F, REAL, Model, F, SETTABLE),
    VARIABLE(VR_T, REAL, Model, T, READ_ONLY),
    VARIABLE(VR_der_x, REAL, Model, der_x, READ_ONLY),
    VARIABLE(VR_der_v, REAL, Model, der_v, READ_ONLY),
    VARIABLE(VR_setupTolerance, REAL, Model, base.tolerance, READ_ONLY),
    VARIABLE(VR_substeps, INTEGER, Model, substeps, SETTABLE),
    VARIABLE(VR_init, INTEGER, Model, init, SETTABLE),
    VARIABLE(VR_damped, BOOLEAN, Model, damped, SETTABLE),
    VARIABLE(VR_label, STRING, Model, label, SETTABLE),
};

static void rhs(const Model *s, const double y[3], double dy[3]) {
    double damping = s->damped ? s->d : 0.0;
    dy[0] = y[1];
    dy[1] = (s->F - damping * y[1] - s->k * y[0]) / s->m;
    dy[2] = damping * y[1] * y[1];
}

static void start(Instance *inst) {
    Model *s = (Model *)inst;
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
}

static fmi2Status check_parameters(Instance *inst) {
    Model *s = (Model *)inst;
    if (!(s->m > 0.0)) {
        log_error(inst, "The parameter m must be > 0.");
        return fmi2Error;
    }
    if (s->init != SteadyState && s->init != InitialState) {
        log_error(inst, "The parameter init must be Init.SteadyState or Init.InitialState.");
        return fmi2Error;
    }
    if (s->substeps < 1 || s->substeps > 1000) {
        log_error(inst, "The parameter substeps must be in 1..1000.");
        return fmi2Error;
    }
    return fmi2OK;
}

static void initialize(Instance *inst) {
    Model *s = (Model *)inst;
    s->E = 0.0;
    if (s->init == SteadyState) {
        s->x = s->F / s->k;
        s->v = 0.0;
    }
}

static void calculate(Instance *inst) {
    Model *s = (Model *)inst;
    double y[3] = {s->x, s->v, s->E}, dy[3];
    rhs(s, y, dy);
    s->T = s->T_start - 273.15 + s->E / s->C;
    s->der_x = dy[0];
    s->der_v = dy[1];
}

static fmi2Status step(Instance *inst, fmi2Real point, fmi2Real communicationStepSize) {
    Model *s = (Model *)inst;
    (void)point;
    if (!(communicationStepSize > 0.0)) {
        log_error(inst, "fmi2DoStep: the communication step size must be > 0.");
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
    return fmi2OK;
}

const Fmu FMU = {
    .guid = "{6a1c3b2e-0f4d-4c8e-9b1a-7d52e4f0c311}",
    .size = sizeof(Model),
    .requiresInstanceName = 1,
    .variables = variables,
    .nvariables = sizeof variables / sizeof variables[0],
    .refusals = {
        [GET] = {
            [REAL] = "fmi2GetReal: unknown value reference.",
            [INTEGER] = "fmi2GetInteger: unknown value reference.",
            [BOOLEAN] = "fmi2GetBoolean: unknown value reference.",
            [STRING] = "fmi2GetString: unknown value reference.",
        },
        [SET] = {
            [REAL] = "fmi2SetReal: unknown or read-only value reference.",
            [INTEGER] = "fmi2SetInteger: unknown value reference.",
            [BOOLEAN] = "fmi2SetBoolean: unknown value reference.",
            [STRING] = "fmi2SetString: unknown value reference or a label of 64 bytes or more.",
        },
    },
    .instantiate = start,
    .enterInitialization = check_parameters,
    .exitInitialization = initialize,
    .calculate = calculate,
    .step = step,
};
