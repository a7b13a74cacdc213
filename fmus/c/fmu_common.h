/*
 * What every C FMU of the project shares: logging through the host's callback, the
 * FMI functions a model without them answers the same way, and FMU state as a copy
 * of the model's state struct. A model file defines its instance struct with a
 * `Host host` member and a state struct, then expands the macros below once.
 */
#ifndef TELEOP_FMU_COMMON_H
#define TELEOP_FMU_COMMON_H

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* A model whose instance owns memory defines FMU_RELEASE(instance), which frees it,
   before it includes this header. */
#ifndef FMU_RELEASE
#define FMU_RELEASE(instance) ((void)(instance))
#endif

/* What an instance keeps of its host: its callbacks, its name, and the FMU's resources
   folder as a path ("": none given). */
typedef struct {
    fmi2CallbackFunctions cb;
    char name[128];
    int logging;
    char resources[4096];
} Host;

/* The resources folder from the location a host gives: a file: URI (FMI 2.0,
   percent-encoded; file:///path or file:/path) or a path (FMI 3.0). */
static void host_resources(Host *h, const char *location)
{
    char *out = h->resources, *last = out + sizeof h->resources - 1;
    if (location && strncmp(location, "file:", 5) == 0) {
        location += 5;
        if (strncmp(location, "//", 2) == 0) {  /* file://host/path: a local host, or none */
            const char *path = strchr(location + 2, '/');
            location = path ? path : "";
        }
        for (unsigned byte; *location && out < last; out++) {
            if (location[0] == '%' && sscanf(location + 1, "%2x", &byte) == 1) { *out = (char)byte; location += 3; }
            else *out = *location++;
        }
    } else for (; location && *location && out < last;) *out++ = *location++;
    while (out > h->resources + 1 && out[-1] == '/') out--;
    *out = '\0';
}

static void host_init(Host *h, fmi2String name, const fmi2CallbackFunctions *cb, fmi2Boolean logging,
                      const char *fallback, fmi2String resources)
{
    if (cb) h->cb = *cb;
    snprintf(h->name, sizeof h->name, "%s", name ? name : fallback);
    h->logging = logging;
    host_resources(h, resources);
}

/* Logs msg. It goes as the format itself, '%' doubled and no arguments: a host that
   takes the callback through a foreign-function interface (fmpy's ctypes) cannot read
   variadic arguments and shows the format as the message. */
static void say(const Host *h, fmi2Status status, const char *msg)
{
    char text[320];
    size_t n = 0;
    for (; *msg && n + 2 < sizeof text; msg++) {
        if (*msg == '%') text[n++] = '%';
        text[n++] = *msg;
    }
    text[n] = '\0';
    if (h->cb.logger) h->cb.logger(h->cb.componentEnvironment, h->name, status, "logError", text);
}

/* Logs that a parameter is out of range, in the Python FMUs' words; returns 0. */
static inline int refuse(const Host *h, const char *name, const char *what, double value)
{
    char msg[160];
    snprintf(msg, sizeof msg, "parameter %s must be %s, got %.17g", name, what, value);
    say(h, fmi2Error, msg);
    return 0;
}

/* Logs that the Enumeration parameter `name` is none of `items` ("0 a; 1 b", the
   words of teleopmodels.kinds.described); returns 0. */
static inline int refuse_option(const Host *h, const char *name, const char *items, int value)
{
    char msg[200];
    snprintf(msg, sizeof msg, "%s must be one of %s; got %d", name, items, value);
    say(h, fmi2Error, msg);
    return 0;
}

/* Logs why `call` refuses value reference vr (names: by value reference, n of them);
   returns fmi2Error. */
static fmi2Status refuse_access(const Host *h, const char *call, fmi2ValueReference vr,
                                const char *const names[], size_t n)
{
    char msg[200];
    if (vr >= n) snprintf(msg, sizeof msg, "%s: no variable has value reference %u", call, (unsigned)vr);
    else snprintf(msg, sizeof msg, "%s: %s (value reference %u) is not of that type, or not settable",
                  call, names[vr], (unsigned)vr);
    say(h, fmi2Error, msg);
    return fmi2Error;
}

/* The FMI functions a model without state kinds, derivatives or asynchronous steps
   answers alike. */
#define FMU_COMMON_FUNCTIONS                                                                                \
const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }                                        \
const char *fmi2GetVersion(void) { return fmi2Version; }                                                    \
fmi2Status fmi2CancelStep(fmi2Component c) { (void)c; return fmi2Error; }                                   \
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,           \
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[],       \
                                        fmi2Real dz[])                                                      \
{ (void)c; (void)u; (void)nu; (void)z; (void)nz; (void)dv; (void)dz; return fmi2Error; }                    \
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,            \
                                       const fmi2Integer order[], const fmi2Real v[])                       \
{ (void)c; (void)vr; (void)n; (void)order; (void)v; return fmi2Error; }                                     \
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,           \
                                        const fmi2Integer order[], fmi2Real v[])                            \
{ (void)c; (void)vr; (void)n; (void)order; (void)v; return fmi2Error; }                                     \
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v)                            \
{ (void)c; (void)k; (void)v; return fmi2Discard; }                                                          \
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)                          \
{ (void)c; (void)k; (void)v; return fmi2Discard; }                                                          \
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v)                    \
{ (void)c; (void)k; (void)v; return fmi2Discard; }                                                          \
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)                    \
{ (void)c; (void)k; (void)v; return fmi2Discard; }                                                          \
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v)                      \
{ (void)c; (void)k; (void)v; return fmi2Discard; }

/* The accessors of one type for a model without variables of it (Type: Integer or
   Boolean): any value reference is refused, named from NAMES (n of them). */
#define FMU_NONE_OF(Type, Instance, NAMES, n)                                                               \
fmi2Status fmi2Get##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2##Type v[])       \
{                                                                                                           \
    (void)v;                                                                                                \
    return nvr ? refuse_access(&((Instance *)c)->host, "fmi2Get" #Type, vr[0], NAMES, n) : fmi2OK;          \
}                                                                                                           \
fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2##Type v[]) \
{                                                                                                           \
    (void)v;                                                                                                \
    return nvr ? refuse_access(&((Instance *)c)->host, "fmi2Set" #Type, vr[0], NAMES, n) : fmi2OK;          \
}

/* The String accessors of a model without String variables. */
#define FMU_NO_STRINGS                                                                                      \
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])          \
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }                                              \
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])    \
{ (void)c; (void)vr; (void)v; return n ? fmi2Error : fmi2OK; }

/* Instantiation (co-simulation only; `start(instance)` sets the defaults), freeing
   (FMU_RELEASE first), and debug logging, for an instance struct Instance with a
   `Host host` member. */
#define FMU_INSTANCE_FUNCTIONS(Instance, fallback_name, start)                                              \
fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,        \
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging)   \
{                                                                                                           \
    (void)guid; (void)visible;                                                                              \
    if (type != fmi2CoSimulation) return NULL;                                                              \
    Instance *x = calloc(1, sizeof *x);                                                                     \
    if (!x) return NULL;                                                                                    \
    host_init(&x->host, name, cb, logging, fallback_name, resources);                                       \
    start(x);                                                                                               \
    return x;                                                                                               \
}                                                                                                           \
void fmi2FreeInstance(fmi2Component c) { FMU_RELEASE((Instance *)c); free(c); }                            \
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[])          \
{                                                                                                           \
    (void)n; (void)cats;                                                                                    \
    ((Instance *)c)->host.logging = on;                                                                     \
    return fmi2OK;                                                                                          \
}

/* The life cycle of a model whose instance struct Instance keeps its state in a member
   `s` with the fields `start_time` and `initializing`: the start time kept, initialization
   mode entered, and left through `initialize(instance)` (0: a parameter refused, fmi2Error;
   it also runs on every get in initialization mode, so the outputs follow the inputs set
   so far), terminate, and reset to `defaults(&instance->s)`. */
#define FMU_LIFECYCLE_FUNCTIONS(Instance, initialize, defaults)                                             \
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,          \
                               fmi2Boolean stopDef, fmi2Real stop)                                          \
{                                                                                                           \
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;                                                     \
    ((Instance *)c)->s.start_time = start;                                                                  \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2EnterInitializationMode(fmi2Component c)                                                     \
{                                                                                                           \
    ((Instance *)c)->s.initializing = 1;                                                                    \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2ExitInitializationMode(fmi2Component c)                                                      \
{                                                                                                           \
    Instance *x = c;                                                                                        \
    if (!initialize(x)) return fmi2Error;                                                                   \
    x->s.initializing = 0;                                                                                  \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }                                       \
fmi2Status fmi2Reset(fmi2Component c)                                                                       \
{                                                                                                           \
    defaults(&((Instance *)c)->s);                                                                          \
    return fmi2OK;                                                                                          \
}

/* The Real accessors of a model whose Reals are the array `r` of its state (the
   instance's member `s`) by value reference: `readable(vr)` and `settable(vr)` say which
   may be got and set; a get in initialization mode first runs `initialize(instance)`
   (the outputs follow the inputs set so far; 0: refused). */
#define FMU_REAL_FUNCTIONS(Instance, initialize, readable, settable, NAMES, n)                              \
fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real v[])           \
{                                                                                                           \
    Instance *x = c;                                                                                        \
    if (x->s.initializing && !initialize(x)) return fmi2Error;                                              \
    for (size_t i = 0; i < nvr; i++) {                                                                      \
        if (!readable(vr[i])) return refuse_access(&x->host, "fmi2GetReal", vr[i], NAMES, n);               \
        v[i] = x->s.r[vr[i]];                                                                               \
    }                                                                                                       \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real v[])     \
{                                                                                                           \
    Instance *x = c;                                                                                        \
    for (size_t i = 0; i < nvr; i++) {                                                                      \
        if (!settable(vr[i])) return refuse_access(&x->host, "fmi2SetReal", vr[i], NAMES, n);               \
        x->s.r[vr[i]] = v[i];                                                                               \
    }                                                                                                       \
    return fmi2OK;                                                                                          \
}

/* The Integer (and Enumeration) accessors of a model whose `integer(state, vr)` gives
   the address of the Integer of value reference vr in its state (the instance's member
   `s`), NULL for any other; refused ones are named from NAMES (n of them). */
#define FMU_INTEGER_FUNCTIONS(Instance, integer, NAMES, n)                                                  \
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer v[])     \
{                                                                                                           \
    Instance *x = c;                                                                                        \
    for (size_t i = 0; i < nvr; i++) {                                                                      \
        const int *p = integer(&x->s, vr[i]);                                                               \
        if (!p) return refuse_access(&x->host, "fmi2GetInteger", vr[i], NAMES, n);                          \
        v[i] = *p;                                                                                          \
    }                                                                                                       \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer v[]) \
{                                                                                                           \
    Instance *x = c;                                                                                        \
    for (size_t i = 0; i < nvr; i++) {                                                                      \
        int *p = integer(&x->s, vr[i]);                                                                     \
        if (!p) return refuse_access(&x->host, "fmi2SetInteger", vr[i], NAMES, n);                          \
        *p = v[i];                                                                                          \
    }                                                                                                       \
    return fmi2OK;                                                                                          \
}

/* FMU state: the whole model state is the member `field` (of type State) of the
   instance struct Instance; get, set, free and (de)serialize copy it whole. */
#define FMU_STATE_FUNCTIONS(Instance, State, field)                                                         \
fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st)                                               \
{                                                                                                           \
    State *copy = *st ? (State *)*st : malloc(sizeof(State));                                               \
    if (!copy) return fmi2Error;                                                                            \
    *copy = ((Instance *)c)->field;                                                                         \
    *st = copy;                                                                                             \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st)                                                \
{                                                                                                           \
    if (!st) return fmi2Error;                                                                              \
    ((Instance *)c)->field = *(State *)st;                                                                  \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st)                                              \
{                                                                                                           \
    (void)c;                                                                                                \
    free(*st);                                                                                              \
    *st = NULL;                                                                                             \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *size)                       \
{                                                                                                           \
    (void)c; (void)st;                                                                                      \
    *size = sizeof(State);                                                                                  \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte bytes[], size_t size)           \
{                                                                                                           \
    (void)c;                                                                                                \
    if (size < sizeof(State)) return fmi2Error;                                                             \
    memcpy(bytes, st, sizeof(State));                                                                       \
    return fmi2OK;                                                                                          \
}                                                                                                           \
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *st)  \
{                                                                                                           \
    (void)c;                                                                                                \
    if (size != sizeof(State)) return fmi2Error;                                                            \
    State *copy = malloc(sizeof(State));                                                                    \
    if (!copy) return fmi2Error;                                                                            \
    memcpy(copy, bytes, sizeof(State));                                                                     \
    *st = copy;                                                                                             \
    return fmi2OK;                                                                                          \
}

#endif
