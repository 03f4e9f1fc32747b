/* TolerancePrinter: shows what fmi2SetupExperiment and fmi2DoStep received. Its outputs
 * are the tolerance (0 when toleranceDefined is false) and toleranceDefined, the start
 * time, the stop time (0 when undefined), and the communication point and step size of
 * the last fmi2DoStep (0 before the first). The first five are what the common
 * fmi2SetupExperiment keeps in every instance; this FMU only shows them. */
#include "fmi2_common.h"

/* Real */
enum { VR_tolerance = 0, VR_startTime, VR_stopTime, VR_lastPoint, VR_lastStep };
/* Boolean */
enum { VR_toleranceDefined = 0, VR_stopTimeDefined = 1 };

typedef struct {
    Instance base;
    double lastPoint, lastStep;
} Printer;

static const Variable variables[] = {
    VARIABLE(VR_tolerance, REAL, Printer, base.tolerance, READ_ONLY),
    VARIABLE(VR_startTime, REAL, Printer, base.startTime, READ_ONLY),
    VARIABLE(VR_stopTime, REAL, Printer, base.stopTime, READ_ONLY),
    VARIABLE(VR_lastPoint, REAL, Printer, lastPoint, READ_ONLY),
    VARIABLE(VR_lastStep, REAL, Printer, lastStep, READ_ONLY),
    VARIABLE(VR_toleranceDefined, BOOLEAN, Printer, base.toleranceDefined, READ_ONLY),
    VARIABLE(VR_stopTimeDefined, BOOLEAN, Printer, base.stopTimeDefined, READ_ONLY),
};

static fmi2Status step(Instance *inst, fmi2Real point, fmi2Real h) {
    Printer *p = (Printer *)inst;
    p->lastPoint = point;
    p->lastStep = h;
    return fmi2OK;
}

const Fmu FMU = {
    .guid = "{d41d8cd9-8f00-3204-a980-0998ecf8427e}",
    .size = sizeof(Printer),
    .variables = variables,
    .nvariables = sizeof variables / sizeof variables[0],
    .step = step,
};
