/*
 * lag: a tiny FMI 2.0 co-simulation FMU written in C, independent of the project's Rust
 * export layer. It proves that the orchestrator loads FMUs from other sources.
 *
 * Model (first-order lag / Dahlquist test equation with an input):
 *     dx/dt = -k x + u,    x(t0) = x0
 *     y     = x + d u                  (direct feedthrough from u)
 * integrated exactly over each communication step with u held constant:
 *     x(t+h) = x e^{-k h} + u (1 - e^{-k h}) / k      (x + u h for k = 0)
 * Also: count (Integer, number of steps done), positive (Boolean, x > 0),
 * n_out = n_in + count (Integer, feedthrough), flag_out = flag_in (Boolean, feedthrough),
 * label (String parameter). fail_at >= 0 makes fmi2DoStep return fmi2Error for a step
 * that would end after fail_at (for failure tests).
 *
 * Build: cc -shared -fPIC -O2 -o lag.so lag.c -lm -DMODEL_GUID='"{...}"'
 * -DOMIT_DOSTEP leaves fmi2DoStep out (for the missing-symbol test).
 */
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef MODEL_GUID
#define MODEL_GUID "{a5bd2b3c-7f0e-4c1f-9f4e-0c1a9b7e1d01}"
#endif

#define EXPORT __attribute__((visibility("default")))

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
typedef enum {
    fmi2DoStepStatus,
    fmi2PendingStatus,
    fmi2LastSuccessfulTime,
    fmi2Terminated
} fmi2StatusKind;

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef void *(*fmi2CallbackAllocateMemory)(size_t, size_t);
typedef void (*fmi2CallbackFreeMemory)(void *);
typedef void (*fmi2StepFinished)(fmi2ComponentEnvironment, fmi2Status);

typedef struct {
    const fmi2CallbackLogger logger;
    const fmi2CallbackAllocateMemory allocateMemory;
    const fmi2CallbackFreeMemory freeMemory;
    const fmi2StepFinished stepFinished;
    const fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

#define fmi2True 1
#define fmi2False 0

enum {
    VR_X = 0, VR_Y, VR_U, VR_K, VR_X0, VR_D, VR_FAIL_AT, VR_COUNT, VR_POSITIVE,
    VR_LABEL, VR_N_IN, VR_N_OUT, VR_FLAG_IN, VR_FLAG_OUT, VR_COUNT_ALL
};

typedef enum { S_INSTANTIATED, S_INIT, S_STEP, S_TERMINATED, S_ERROR } State;

typedef struct {
    char name[128];
    fmi2CallbackLogger logger;
    fmi2CallbackFreeMemory free_memory;
    fmi2ComponentEnvironment env;
    State state;
    double t0, time;
    long steps;
    double x, u, k, x0, d, fail_at;
    int n_in, flag_in;
    char label[256];
} Lag;

static void logf_(Lag *m, fmi2Status st, const char *cat, const char *fmt, ...) {
    char buf[512];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    if (m && m->logger) m->logger(m->env, m->name, st, cat, "%s", buf);
}

EXPORT const char *fmi2GetTypesPlatform(void) { return "default"; }
EXPORT const char *fmi2GetVersion(void) { return "2.0"; }

EXPORT fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n,
                                      const fmi2String cats[]) {
    (void)on; (void)n; (void)cats;
    return c ? fmi2OK : fmi2Error;
}

EXPORT fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid,
                                     fmi2String resources, const fmi2CallbackFunctions *f,
                                     fmi2Boolean visible, fmi2Boolean logging) {
    (void)resources; (void)visible; (void)logging;
    if (!f || !f->allocateMemory || !name) return NULL;
    Lag tmp;
    memset(&tmp, 0, sizeof tmp);
    snprintf(tmp.name, sizeof tmp.name, "%s", name);
    tmp.logger = f->logger;
    tmp.env = f->componentEnvironment;
    if (!guid || strcmp(guid, MODEL_GUID) != 0) {
        logf_(&tmp, fmi2Error, "logStatusError", "GUID %s does not match the binary's %s",
              guid ? guid : "(null)", MODEL_GUID);
        return NULL;
    }
    if (type != fmi2CoSimulation) {
        logf_(&tmp, fmi2Error, "logStatusError", "only co-simulation is supported");
        return NULL;
    }
    Lag *m = (Lag *)f->allocateMemory(1, sizeof(Lag));
    if (!m) return NULL;
    *m = tmp;
    m->free_memory = f->freeMemory;
    m->state = S_INSTANTIATED;
    m->k = 1.0;
    m->x0 = 1.0;
    m->d = 0.5;
    m->fail_at = -1.0;
    snprintf(m->label, sizeof m->label, "lag");
    return m;
}

EXPORT void fmi2FreeInstance(fmi2Component c) {
    Lag *m = (Lag *)c;
    if (!m) return;
    if (m->free_memory) m->free_memory(m); else free(m);
}

EXPORT fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol,
                                      fmi2Real start, fmi2Boolean stopDef, fmi2Real stop) {
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    Lag *m = (Lag *)c;
    if (!m || m->state != S_INSTANTIATED) return fmi2Error;
    m->t0 = start;
    m->time = start;
    return fmi2OK;
}

EXPORT fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    Lag *m = (Lag *)c;
    if (!m || m->state != S_INSTANTIATED) return fmi2Error;
    m->state = S_INIT;
    return fmi2OK;
}

EXPORT fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    Lag *m = (Lag *)c;
    if (!m || m->state != S_INIT) return fmi2Error;
    m->x = m->x0;
    m->state = S_STEP;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Terminate(fmi2Component c) {
    Lag *m = (Lag *)c;
    if (!m || m->state != S_STEP) return fmi2Error;
    m->state = S_TERMINATED;
    return fmi2OK;
}

EXPORT fmi2Status fmi2Reset(fmi2Component c) {
    Lag *m = (Lag *)c;
    if (!m) return fmi2Error;
    m->state = S_INSTANTIATED;
    m->k = 1.0; m->x0 = 1.0; m->d = 0.5; m->fail_at = -1.0; m->u = 0; m->steps = 0;
    return fmi2OK;
}

static double current_x(const Lag *m) { return m->state == S_INIT ? m->x0 : m->x; }

EXPORT fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              fmi2Real v[]) {
    Lag *m = (Lag *)c;
    if (!m) return fmi2Error;
    if (n > 0 && (!vr || !v)) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_X: v[i] = current_x(m); break;
        case VR_Y: v[i] = current_x(m) + m->d * m->u; break;
        case VR_U: v[i] = m->u; break;
        case VR_K: v[i] = m->k; break;
        case VR_X0: v[i] = m->x0; break;
        case VR_D: v[i] = m->d; break;
        case VR_FAIL_AT: v[i] = m->fail_at; break;
        default:
            logf_(m, fmi2Error, "logStatusError", "fmi2GetReal: unknown value reference %u", vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Integer v[]) {
    Lag *m = (Lag *)c;
    if (!m) return fmi2Error;
    if (n > 0 && (!vr || !v)) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_COUNT: v[i] = (int)m->steps; break;
        case VR_N_IN: v[i] = m->n_in; break;
        case VR_N_OUT: v[i] = m->n_in + (int)m->steps; break;
        default: return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 fmi2Boolean v[]) {
    Lag *m = (Lag *)c;
    if (!m) return fmi2Error;
    if (n > 0 && (!vr || !v)) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        switch (vr[i]) {
        case VR_POSITIVE: v[i] = current_x(m) > 0 ? fmi2True : fmi2False; break;
        case VR_FLAG_IN:
        case VR_FLAG_OUT: v[i] = m->flag_in; break;
        default: return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                fmi2String v[]) {
    Lag *m = (Lag *)c;
    if (!m) return fmi2Error;
    if (n > 0 && (!vr || !v)) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_LABEL) return fmi2Error;
        v[i] = m->label;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                              const fmi2Real v[]) {
    Lag *m = (Lag *)c;
    if (!m) return fmi2Error;
    if (n > 0 && (!vr || !v)) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        int param = vr[i] == VR_K || vr[i] == VR_X0 || vr[i] == VR_D || vr[i] == VR_FAIL_AT;
        if (param && m->state == S_STEP) {
            logf_(m, fmi2Error, "logStatusError", "parameter %u cannot be set after initialization", vr[i]);
            return fmi2Error;
        }
        switch (vr[i]) {
        case VR_U: m->u = v[i]; break;
        case VR_K: m->k = v[i]; break;
        case VR_X0: m->x0 = v[i]; break;
        case VR_D: m->d = v[i]; break;
        case VR_FAIL_AT: m->fail_at = v[i]; break;
        default:
            logf_(m, fmi2Error, "logStatusError", "fmi2SetReal: value reference %u cannot be set", vr[i]);
            return fmi2Error;
        }
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Integer v[]) {
    Lag *m = (Lag *)c;
    if (!m) return fmi2Error;
    if (n > 0 && (!vr || !v)) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_N_IN) return fmi2Error;
        m->n_in = v[i];
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                 const fmi2Boolean v[]) {
    Lag *m = (Lag *)c;
    if (!m) return fmi2Error;
    if (n > 0 && (!vr || !v)) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_FLAG_IN) return fmi2Error;
        m->flag_in = v[i] ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                const fmi2String v[]) {
    Lag *m = (Lag *)c;
    if (!m) return fmi2Error;
    if (n > 0 && (!vr || !v)) return fmi2Error;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_LABEL || !v[i]) return fmi2Error;
        snprintf(m->label, sizeof m->label, "%s", v[i]);
    }
    return fmi2OK;
}

EXPORT fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s) { (void)c; (void)s; return fmi2Error; }
EXPORT fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n) {
    (void)c; (void)s; (void)n; return fmi2Error;
}
EXPORT fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n) {
    (void)c; (void)s; (void)b; (void)n; return fmi2Error;
}
EXPORT fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n,
                                          fmi2FMUstate *s) {
    (void)c; (void)b; (void)n; (void)s; return fmi2Error;
}
EXPORT fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[],
                                               size_t nu, const fmi2ValueReference z[], size_t nz,
                                               const fmi2Real dz[], fmi2Real du[]) {
    (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dz; (void)du; return fmi2Error;
}
EXPORT fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                              size_t n, const fmi2Integer o[], const fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error;
}
EXPORT fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[],
                                               size_t n, const fmi2Integer o[], fmi2Real v[]) {
    (void)c; (void)vr; (void)n; (void)o; (void)v; return fmi2Error;
}

#ifndef OMIT_DOSTEP
EXPORT fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSet) {
    (void)noSet;
    Lag *m = (Lag *)c;
    if (!m || m->state != S_STEP) return fmi2Error;
    if (!(h > 0)) {
        logf_(m, fmi2Error, "logStatusError", "step size %g must be > 0", h);
        return fmi2Error;
    }
    if (fabs(t - m->time) > 1e-9 * (fabs(t) > 1 ? fabs(t) : 1)) {
        logf_(m, fmi2Error, "logStatusError", "communication point %.17g does not match time %.17g",
              t, m->time);
        return fmi2Error;
    }
    if (m->fail_at >= 0 && t + h > m->fail_at + 1e-12) {
        logf_(m, fmi2Error, "logStatusError", "fail_at = %g reached (step from %g)", m->fail_at, t);
        m->state = S_ERROR;
        return fmi2Error;
    }
    if (m->k != 0) {
        double e = exp(-m->k * h);
        m->x = m->x * e + m->u * (1.0 - e) / m->k;
    } else {
        m->x = m->x + m->u * h;
    }
    m->steps += 1;
    m->time = m->t0 + (double)m->steps * h;
    return fmi2OK;
}
#endif

EXPORT fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }
EXPORT fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *v) {
    (void)c; (void)s; (void)v; return fmi2Discard;
}
EXPORT fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *v) {
    Lag *m = (Lag *)c;
    if (!m || !v || s != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = m->time;
    return fmi2OK;
}
EXPORT fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *v) {
    (void)c; (void)s; (void)v; return fmi2Discard;
}
EXPORT fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *v) {
    (void)c; (void)s; (void)v; return fmi2Discard;
}
EXPORT fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *v) {
    (void)c; (void)s; (void)v; return fmi2Discard;
}
