/* A minimal FMI 3.0 co-simulation FMU written independently of the project's export layer, the
 * model of decay.c: x' = -k x + u, integrated with forward Euler over each communication step,
 * so that x_n = x0 (1 - k h)^n for u = 0; output y = 3 u has direct feedthrough from input u,
 * so the FMU has Event Mode (hasEventMode = true) and an importer must read y in Event Mode.
 * It checks the FMI 3.0 co-simulation state machine it needs (section 4.2): calls out of order,
 * and a get after a set in Step Mode without fmi3DoStep in between, return fmi3Error with a
 * log message.
 * Compiled with -DLOG_STATUS=s the first fmi3DoStep logs a message with status number s; with
 * -DRETURN_STATUS=s it returns s from the first fmi3DoStep; with -DOMIT_DO_STEP it does not
 * export fmi3DoStep; with -DMARKER="path", loading the library creates the file at path (a
 * constructor), which shows whether a master opened it. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef void *fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef double fmi3Float64;
typedef int32_t fmi3Int32;
typedef bool fmi3Boolean;
typedef const char *fmi3String;
typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean *, fmi3Float64 *);

#define EXPORT __attribute__((visibility("default")))
#define TOKEN "{6f1b2c2e-decay-4d0c-9a7e-000000000003}"
enum { VR_X, VR_K, VR_X0, VR_FAIL_AT, VR_U, VR_N, VR_LOW, VR_Y };
typedef enum { INSTANTIATED, INITIALIZATION, EVENT, STEP, TERMINATED } State;
static const char *STATE_NAMES[] = {"Instantiated", "Initialization Mode", "Event Mode",
                                    "Step Mode", "Terminated"};

typedef struct {
    double x, k, x0, fail_at, u, t;
    int n;
    State state;
    bool event_mode_used, set_in_step_mode;
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
} Model;

static void defaults(Model *m) {
    m->k = 2.0;
    m->x0 = 1.0;
    m->fail_at = 1e300;
    m->u = 0.0;
    m->x = m->x0;
    m->t = 0.0;
    m->n = 0;
    m->state = INSTANTIATED;
    m->set_in_step_mode = false;
}

static fmi3Status refuse(Model *m, const char *call, const char *why) {
    char text[256];
    snprintf(text, sizeof text, "%s in %s: %s", call, STATE_NAMES[m->state], why);
    m->log(m->env, fmi3Error, "logStatusError", text);
    return fmi3Error;
}

#ifdef MARKER
__attribute__((constructor)) static void leave_a_mark(void) {
    FILE *f = fopen(MARKER, "w");
    if (f) fclose(f);
}
#endif

/* The call is allowed in state a or b. */
static bool in(Model *m, State a, State b) { return m->state == a || m->state == b; }

EXPORT const char *fmi3GetVersion(void) { return "3.0"; }
EXPORT fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cat[]) {
    (void)on; (void)n; (void)cat;
    return c ? fmi3OK : fmi3Error;
}

EXPORT fmi3Instance fmi3InstantiateCoSimulation(
    fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
    fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
    const fmi3ValueReference required[], size_t nRequired, fmi3InstanceEnvironment env,
    fmi3LogMessageCallback log, fmi3IntermediateUpdateCallback intermediate) {
    (void)name; (void)resources; (void)visible; (void)logging; (void)earlyReturnAllowed;
    (void)required; (void)nRequired; (void)intermediate;
    if (!log) return NULL;
    if (!token || strcmp(token, TOKEN) != 0) {
        log(env, fmi3Error, "logStatusError", "wrong instantiation token, expected " TOKEN);
        return NULL;
    }
    Model *m = calloc(1, sizeof(Model));
    if (!m) return NULL;
    defaults(m);
    m->event_mode_used = eventModeUsed;
    m->log = log;
    m->env = env;
    return m;
}

EXPORT void fmi3FreeInstance(fmi3Instance c) { free(c); }
EXPORT fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean tolDef, fmi3Float64 tol,
                                              fmi3Float64 start, fmi3Boolean stopDef, fmi3Float64 stop) {
    Model *m = c;
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    if (m->state != INSTANTIATED) return refuse(m, "fmi3EnterInitializationMode", "not allowed");
    m->t = start;
    m->state = INITIALIZATION;
    return fmi3OK;
}
EXPORT fmi3Status fmi3ExitInitializationMode(fmi3Instance c) {
    Model *m = c;
    if (m->state != INITIALIZATION) return refuse(m, "fmi3ExitInitializationMode", "not allowed");
    if (m->k < 0) return refuse(m, "fmi3ExitInitializationMode", "k must not be negative");
    m->x = m->x0;
    m->n = 0;
    m->state = m->event_mode_used ? EVENT : STEP;
    return fmi3OK;
}
EXPORT fmi3Status fmi3EnterEventMode(fmi3Instance c) {
    Model *m = c;
    if (m->state != STEP || !m->event_mode_used) return refuse(m, "fmi3EnterEventMode", "not allowed");
    m->state = EVENT;
    m->set_in_step_mode = false;
    return fmi3OK;
}
EXPORT fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *again, fmi3Boolean *terminate,
                                           fmi3Boolean *nominals, fmi3Boolean *values,
                                           fmi3Boolean *timeDefined, fmi3Float64 *time) {
    Model *m = c;
    if (m->state != EVENT) return refuse(m, "fmi3UpdateDiscreteStates", "not allowed");
    *again = false; *terminate = false; *nominals = false; *values = false; *timeDefined = false;
    *time = 0.0;
    return fmi3OK;
}
EXPORT fmi3Status fmi3EnterStepMode(fmi3Instance c) {
    Model *m = c;
    if (m->state != EVENT) return refuse(m, "fmi3EnterStepMode", "not allowed");
    m->state = STEP;
    return fmi3OK;
}
EXPORT fmi3Status fmi3Terminate(fmi3Instance c) {
    Model *m = c;
    if (!in(m, EVENT, STEP)) return refuse(m, "fmi3Terminate", "not allowed");
    m->state = TERMINATED;
    return fmi3OK;
}
EXPORT fmi3Status fmi3Reset(fmi3Instance c) { defaults(c); return fmi3OK; }

static fmi3Status before_get(Model *m, const char *call) {
    if (m->state == INSTANTIATED) return refuse(m, call, "not allowed");
    if (m->state == STEP && m->set_in_step_mode)
        return refuse(m, call, "a get after a set needs fmi3DoStep in between");
    return fmi3OK;
}
static fmi3Status before_set(Model *m, const char *call) {
    if (m->state == TERMINATED) return refuse(m, call, "not allowed");
    if (m->state == STEP) m->set_in_step_mode = true;
    return fmi3OK;
}

EXPORT fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                 fmi3Float64 value[], size_t nValues) {
    Model *m = c;
    if (nValues != nvr) return refuse(m, "fmi3GetFloat64", "nValues differs");
    if (before_get(m, "fmi3GetFloat64") != fmi3OK) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case VR_X: value[i] = m->x; break;
        case VR_K: value[i] = m->k; break;
        case VR_X0: value[i] = m->x0; break;
        case VR_FAIL_AT: value[i] = m->fail_at; break;
        case VR_U: value[i] = m->u; break;
        case VR_Y: value[i] = 3.0 * m->u; break;
        default: return refuse(m, "fmi3GetFloat64", "unknown value reference");
        }
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                 const fmi3Float64 value[], size_t nValues) {
    Model *m = c;
    if (nValues != nvr) return refuse(m, "fmi3SetFloat64", "nValues differs");
    if (before_set(m, "fmi3SetFloat64") != fmi3OK) return fmi3Error;
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case VR_K: m->k = value[i]; break;
        case VR_X0: m->x0 = value[i]; break;
        case VR_FAIL_AT: m->fail_at = value[i]; break;
        case VR_U: m->u = value[i]; break;
        default: return refuse(m, "fmi3SetFloat64", "unknown value reference");
        }
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                               fmi3Int32 value[], size_t nValues) {
    Model *m = c;
    if (before_get(m, "fmi3GetInt32") != fmi3OK) return fmi3Error;
    for (size_t i = 0; i < nvr && i < nValues; i++) {
        if (vr[i] != VR_N) return refuse(m, "fmi3GetInt32", "unknown value reference");
        value[i] = m->n;
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                 fmi3Boolean value[], size_t nValues) {
    Model *m = c;
    if (before_get(m, "fmi3GetBoolean") != fmi3OK) return fmi3Error;
    for (size_t i = 0; i < nvr && i < nValues; i++) {
        if (vr[i] != VR_LOW) return refuse(m, "fmi3GetBoolean", "unknown value reference");
        value[i] = m->x < 0.5;
    }
    return fmi3OK;
}
EXPORT fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                fmi3String value[], size_t nValues) {
    (void)c; (void)vr; (void)value; (void)nValues;
    return nvr == 0 ? fmi3OK : fmi3Error;
}
EXPORT fmi3Status fmi3SetInt32(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                               const fmi3Int32 value[], size_t nValues) {
    (void)c; (void)vr; (void)value; (void)nValues;
    return nvr == 0 ? fmi3OK : fmi3Error;
}
EXPORT fmi3Status fmi3SetBoolean(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                 const fmi3Boolean value[], size_t nValues) {
    (void)c; (void)vr; (void)value; (void)nValues;
    return nvr == 0 ? fmi3OK : fmi3Error;
}
EXPORT fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr,
                                const fmi3String value[], size_t nValues) {
    (void)c; (void)vr; (void)value; (void)nValues;
    return nvr == 0 ? fmi3OK : fmi3Error;
}

#ifndef OMIT_DO_STEP
EXPORT fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                             fmi3Boolean *event, fmi3Boolean *terminate, fmi3Boolean *early,
                             fmi3Float64 *last) {
    Model *m = c;
    (void)noSetPrior;
    if (m->state != STEP) return refuse(m, "fmi3DoStep", "not allowed");
    *event = false; *terminate = false; *early = false;
    *last = t;
    if (t >= m->fail_at) return refuse(m, "fmi3DoStep", "fail_at reached");
#ifdef LOG_STATUS
    if (m->n == 0) m->log(m->env, (fmi3Status)LOG_STATUS, "logOdd", "first step logged with an odd status");
#endif
#ifdef RETURN_STATUS
    if (m->n == 0) return (fmi3Status)RETURN_STATUS;
#endif
    m->x = m->x + h * (-m->k * m->x + m->u);
    m->n += 1;
    m->t = t + h;
    *last = m->t;
    m->set_in_step_mode = false;
    return fmi3OK;
}
#endif

/* Not supported: every FMI 3.0 binary exports them anyway. */
EXPORT fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *s) { (void)c; (void)s; return fmi3Error; }
EXPORT fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s) { (void)c; (void)s; return fmi3Error; }
EXPORT fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *s) { (void)c; (void)s; return fmi3Error; }
