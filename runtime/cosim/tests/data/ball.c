/* A minimal FMI 2.0 Model Exchange FMU written independently of the project's export layer: a
 * ball falling from h0 at rest under gravity g, bouncing on the floor h = 0 with restitution e,
 * and kicked upwards by dv at the time t_kick (a time event).
 *
 *   h' = v,  v' = -g;   state event when h falls to 0 (event indicator z = h): v = -e v and h is
 *   set to the smallest positive double, so the ball leaves the floor within the domain z > 0;
 *   time event at t_kick: v = v + dv.
 *
 * Outputs: h, v, and bounces (the number of bounces so far, a discrete Integer).
 * Compiled with -DNAN_AFTER=t, fmi2GetDerivatives gives a NaN velocity derivative from time t on.
 * Compiled with -DSTEP_EVENT_EVERY=n, every n-th fmi2CompletedIntegratorStep asks for Event Mode
 * (a step event, at which nothing changes).
 * fmi2GetEventIndicators refuses (fmi2Error and a log line) an ni other than 1, and
 * fmi2GetDerivatives and the state functions an nx other than 2. */
#include <float.h>
#include <math.h>
#include <stddef.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;
typedef struct {
    fmi2Boolean newDiscreteStatesNeeded;
    fmi2Boolean terminateSimulation;
    fmi2Boolean nominalsOfContinuousStatesChanged;
    fmi2Boolean valuesOfContinuousStatesChanged;
    fmi2Boolean nextEventTimeDefined;
    fmi2Real nextEventTime;
} fmi2EventInfo;

#define EXPORT __attribute__((visibility("default")))
#define GUID "{0b5c1d3e-ball-4e2f-8a1b-000000000002}"
enum { VR_H, VR_V, VR_DER_H, VR_DER_V, VR_G, VR_E, VR_H0, VR_T_KICK, VR_DV, VR_BOUNCES };
enum { INSTANTIATED, INITIALIZATION, EVENT, CONTINUOUS, TERMINATED };

typedef struct {
    double h, v, g, e, h0, t_kick, dv, t;
    int bounces, kicked, mode, completed;
    fmi2CallbackFunctions cb;
    char name[64];
} Model;

static void defaults(Model *m) {
    m->g = 9.81;
    m->e = 0.7;
    m->h0 = 1.0;
    m->t_kick = 1e300;
    m->dv = 0.0;
    m->h = m->h0;
    m->v = 0.0;
    m->t = 0.0;
    m->bounces = 0;
    m->kicked = 0;
    m->mode = INSTANTIATED;
}

static fmi2Status refuse(Model *m, const char *message) {
    if (m->cb.logger) m->cb.logger(m->cb.componentEnvironment, m->name, fmi2Error, "logStatusError", "%s", message);
    return fmi2Error;
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }
EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[]) {
    (void)on; (void)n; (void)cat;
    return c ? fmi2OK : fmi2Error;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                                     const fmi2CallbackFunctions *f, fmi2Boolean visible, fmi2Boolean logging) {
    (void)res; (void)visible; (void)logging;
    if (type != fmi2ModelExchange || !guid || strcmp(guid, GUID) != 0 || !f) return NULL;
    Model *m = calloc(1, sizeof(Model));
    if (!m) return NULL;
    defaults(m);
    m->cb = *f;
    strncpy(m->name, name ? name : "", sizeof m->name - 1);
    return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) { free(c); }

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real start,
                                      fmi2Boolean stop_defined, fmi2Real stop) {
    (void)tol_defined; (void)tol; (void)stop_defined; (void)stop;
    Model *m = c;
    m->t = start;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Model *m = c;
    if (m->mode != INSTANTIATED) return refuse(m, "fmi2EnterInitializationMode: illegal call sequence");
    m->mode = INITIALIZATION;
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Model *m = c;
    if (m->mode != INITIALIZATION) return refuse(m, "fmi2ExitInitializationMode: illegal call sequence");
    m->h = m->h0;
    m->v = 0.0;
    m->mode = EVENT;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    ((Model *)c)->mode = TERMINATED;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Model *m = c;
    fmi2CallbackFunctions cb = m->cb;
    defaults(m);
    m->cb = cb;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterEventMode(fmi2Component c) {
    Model *m = c;
    if (m->mode != CONTINUOUS) return refuse(m, "fmi2EnterEventMode: illegal call sequence");
    m->mode = EVENT;
    return fmi2OK;
}

EXPORT fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *info) {
    Model *m = c;
    if (m->mode != EVENT) return refuse(m, "fmi2NewDiscreteStates: illegal call sequence");
    memset(info, 0, sizeof *info);
    if (m->h <= 0.0 && m->v < 0.0) {
        m->v = -m->e * m->v;
        m->h = DBL_MIN;
        m->bounces += 1;
        info->valuesOfContinuousStatesChanged = 1;
    }
    if (!m->kicked && m->t >= m->t_kick) {
        m->v += m->dv;
        m->kicked = 1;
        info->valuesOfContinuousStatesChanged = 1;
    }
    if (!m->kicked && m->t_kick < 1e300) {
        info->nextEventTimeDefined = 1;
        info->nextEventTime = m->t_kick;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c) {
    Model *m = c;
    if (m->mode != EVENT) return refuse(m, "fmi2EnterContinuousTimeMode: illegal call sequence");
    m->mode = CONTINUOUS;
    return fmi2OK;
}

EXPORT fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean no_set, fmi2Boolean *enter,
                                              fmi2Boolean *terminate) {
    Model *m = c;
    (void)no_set;
    if (m->mode != CONTINUOUS) return refuse(m, "fmi2CompletedIntegratorStep: illegal call sequence");
    *enter = 0;
    *terminate = 0;
    m->completed += 1;
#ifdef STEP_EVENT_EVERY
    if (m->completed % STEP_EVENT_EVERY == 0) *enter = 1;
#endif
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetTime(fmi2Component c, fmi2Real t) {
    ((Model *)c)->t = t;
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx) {
    Model *m = c;
    if (nx != 2) return refuse(m, "fmi2SetContinuousStates: nx must be 2");
    if (m->mode != CONTINUOUS) return refuse(m, "fmi2SetContinuousStates: illegal call sequence");
    m->h = x[0];
    m->v = x[1];
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Model *m = c;
    if (nx != 2) return refuse(m, "fmi2GetContinuousStates: nx must be 2");
    x[0] = m->h;
    x[1] = m->v;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x[], size_t nx) {
    Model *m = c;
    if (nx != 2) return refuse(m, "fmi2GetNominalsOfContinuousStates: nx must be 2");
    x[0] = 1.0;
    x[1] = 1.0;
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real dx[], size_t nx) {
    Model *m = c;
    if (nx != 2) return refuse(m, "fmi2GetDerivatives: nx must be 2");
    dx[0] = m->v;
    dx[1] = -m->g;
#ifdef NAN_AFTER
    if (m->t >= NAN_AFTER) dx[1] = NAN;
#endif
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real z[], size_t ni) {
    Model *m = c;
    if (ni != 1) return refuse(m, "fmi2GetEventIndicators: the FMU has 1 event indicator");
    z[0] = m->h;
    return fmi2OK;
}

static int real_ref(Model *m, fmi2ValueReference vr, double **p) {
    switch (vr) {
    case VR_H: *p = &m->h; return 1;
    case VR_V: *p = &m->v; return 1;
    case VR_G: *p = &m->g; return 1;
    case VR_E: *p = &m->e; return 1;
    case VR_H0: *p = &m->h0; return 1;
    case VR_T_KICK: *p = &m->t_kick; return 1;
    case VR_DV: *p = &m->dv; return 1;
    default: return 0;
    }
}

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        double *p;
        if (vr[i] == VR_DER_H) v[i] = m->v;
        else if (vr[i] == VR_DER_V) v[i] = -m->g;
        else if (real_ref(m, vr[i], &p)) v[i] = *p;
        else return refuse(m, "fmi2GetReal: unknown value reference");
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        double *p;
        if (vr[i] < VR_G || !real_ref(m, vr[i], &p)) return refuse(m, "fmi2SetReal: not a parameter");
        *p = v[i];
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[]) {
    Model *m = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_BOUNCES) return refuse(m, "fmi2GetInteger: unknown value reference");
        v[i] = m->bounces;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : refuse(c, "fmi2GetBoolean: no Boolean variables");
}
EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : refuse(c, "fmi2GetString: no String variables");
}
EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : refuse(c, "fmi2SetInteger: no Integer inputs or parameters");
}
EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : refuse(c, "fmi2SetBoolean: no Boolean variables");
}
EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[]) {
    (void)vr; (void)v;
    return n == 0 ? fmi2OK : refuse(c, "fmi2SetString: no String variables");
}
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) {
    (void)s;
    return refuse(c, "fmi2FreeFMUstate: FMU states are not supported");
}
