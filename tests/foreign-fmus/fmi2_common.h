/* What the foreign test FMUs share. fmi2_common.c implements every FMI 2.0 function
 * once; an FMU's own .c describes itself in one `const Fmu FMU`: its GUID, a table of its
 * variables, and hooks for what only it does (start values, equations, checks, its
 * logger misuse). The FMUs differ in what they are built to test, not in the FMI
 * plumbing, so the plumbing is said once here.
 *
 * An FMU's instance struct begins with an `Instance` (the common state); the variable
 * table gives each variable's place in that struct as an offset, so the table is a
 * constant, the same for every instance. */
#ifndef FOREIGN_FMI2_COMMON_H
#define FOREIGN_FMI2_COMMON_H

#include <stddef.h>

#include "fmi2_min.h"

#if defined(__GNUC__)
/* Shared between the FMU's translation units, not exported from the .so. */
#define FMI2_HIDDEN __attribute__((visibility("hidden")))
#else
#define FMI2_HIDDEN
#endif

typedef enum { REAL, INTEGER, BOOLEAN, STRING } VariableType;

/* Whether fmi2Set<Type> may write a variable (parameters and inputs) or only fmi2Get<Type>
 * may read it (outputs, locals, calculated parameters). */
typedef enum { READ_ONLY, SETTABLE } Access;

/* One variable. Real is an fmi2Real, Integer and Boolean an int, String a char array of
 * `size` bytes (fmi2SetString refuses a value that does not fit with its NUL). Value
 * references are per type, as FMI 2.0 allows: (vr, type) names a variable. */
typedef struct {
    fmi2ValueReference vr;
    VariableType type;
    size_t offset; /* in the FMU's instance struct */
    Access access;
    size_t size;   /* String only */
} Variable;

/* A table row: VARIABLE(VR_x, REAL, Model, x, SETTABLE). */
#define VARIABLE(vr, type, Struct, field, access) \
    { (vr), (type), offsetof(Struct, field), (access), sizeof(((Struct *)0)->field) }

enum { GET, SET };

typedef struct Fmu Fmu;

/* The common state at the start of every instance. */
typedef struct {
    const Fmu *fmu;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment environment;
    fmi2CallbackFreeMemory release; /* frees what fmi2Instantiate allocated */
    char *name;                     /* a copy of instanceName ("" for NULL) */
    int loggingOn;
    /* What fmi2SetupExperiment received, with 0 for a value it said is undefined. */
    int toleranceDefined, stopTimeDefined;
    fmi2Real tolerance, startTime, stopTime;
    /* The start time, then the end of the last successful step. */
    fmi2Real time;
} Instance;

struct Fmu {
    const char *guid;
    size_t size; /* of the FMU's instance struct */
    /* As in the modelDescription.xml: allocate with calloc, not the importer's callbacks. */
    int canNotUseMemoryManagementFunctions;
    /* fmi2Instantiate refuses a NULL instanceName (the standard requires one; most FMUs
     * here make do with ""). */
    int requiresInstanceName;
    /* How log_error hands its message to the logger: as the format itself (0), or as the
     * argument of the format "%s" (1), as OpenModelica's FMUs do. */
    int messageAsArgument;
    const Variable *variables;
    size_t nvariables;
    /* What fmi2Get<Type> and fmi2Set<Type> log when they refuse a value reference,
     * [GET or SET][type]; NULL: they refuse without a word. */
    const char *refusals[2][4];

    /* Hooks; NULL for an FMU that does nothing there. The instance is zeroed and its
     * Instance part filled before `instantiate`. */
    void (*instantiate)(Instance *);                 /* start values */
    fmi2Status (*enterInitialization)(Instance *);   /* checks of the parameters */
    void (*exitInitialization)(Instance *);
    fmi2Status (*reset)(Instance *);                 /* NULL: fmi2Reset is fmi2Error */
    void (*calculate)(Instance *);                   /* before a get: calculated variables */
    void (*changed)(Instance *);                     /* after a successful set */
    /* The step from `point` to point + h; on fmi2OK the common code moves `time`. */
    fmi2Status (*step)(Instance *, fmi2Real point, fmi2Real h);
};

/* The FMU's description, defined in its own .c. */
FMI2_HIDDEN extern const Fmu FMU;

/* Logs `message` with fmi2Error in the category logStatusError, the way FMU.messageAsArgument
 * says; nothing when the importer gave no logger. */
FMI2_HIDDEN void log_error(Instance *inst, const char *message);

#endif
