/*
 * Fmi3Probe: an FMI 3.0 co-simulation FMU standing in for a model exported by another
 * tool (tests/fmi3_probe.py writes its model descriptions). A variable of every FMI 3.0
 * type as parameter, input and output; arrays (fixed, two-dimensional, and one sized by
 * a structural parameter); a time event that asks for event handling (or, where the
 * importer allows it, returns early); self-termination; the step it was given.
 *
 * Outputs are computed from the inputs, the time and the step count whenever they are
 * read: y64 = gain u64 + t, y32 = p32 u32 (in float), each integer y = u + p + steps in
 * its own type (wrapping), yb = ub xor pb xor (steps odd), ymode = umode or else mode,
 * ya[i] = k[i] ua[i], m[i,j] = 10 i + j + t, w[i] = i t (i, j from 1).
 */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "fmi3_unsupported.h"

enum Kind { F64, F32, I8, U8, I16, U16, I32, U32, I64, U64, BOOL, ENUM, STR, BIN };
#define MAX_W 16

typedef struct {
    fmi3LogMessageCallback log;
    fmi3InstanceEnvironment env;
    int event_mode, early_allowed, configuring, initializing;
    double time;
    int64_t steps;
    double gain, u64, y64;
    float p32, u32, y32;
    int8_t i8[3]; uint8_t u8[3]; int16_t i16[3]; uint16_t u16[3];
    int32_t i32[3]; uint32_t u32v[3]; int64_t i64[3]; uint64_t u64v[3];
    bool pb, ub, yb;
    int64_t mode, umode, ymode;
    char label[64];
    uint8_t blob[32];
    size_t blob_n;
    int32_t label_len, blob_sum;
    double k[3], ua[3], ya[3], m[6];
    uint64_t n;
    double w[MAX_W];
    double event_time, stop_time, h_out;
    int32_t events;
    bool pending, event_done, mode_used;
} P;

typedef struct { int kind; size_t offset; size_t count; int settable; int exists; } Var;
#define AT(f) offsetof(P, f), 
/* by value reference; count 0: the structural parameter n elements */
static const Var VARS[] = {
    [1] = {F64, AT(gain) 1, 1, 1}, [2] = {F64, AT(u64) 1, 1, 1}, [3] = {F64, AT(y64) 1, 0, 1},
    [4] = {F32, AT(p32) 1, 1, 1}, [5] = {F32, AT(u32) 1, 1, 1}, [6] = {F32, AT(y32) 1, 0, 1},
    [7] = {I8, AT(i8[0]) 1, 1, 1}, [8] = {I8, AT(i8[1]) 1, 1, 1}, [9] = {I8, AT(i8[2]) 1, 0, 1},
    [10] = {U8, AT(u8[0]) 1, 1, 1}, [11] = {U8, AT(u8[1]) 1, 1, 1}, [12] = {U8, AT(u8[2]) 1, 0, 1},
    [13] = {I16, AT(i16[0]) 1, 1, 1}, [14] = {I16, AT(i16[1]) 1, 1, 1}, [15] = {I16, AT(i16[2]) 1, 0, 1},
    [16] = {U16, AT(u16[0]) 1, 1, 1}, [17] = {U16, AT(u16[1]) 1, 1, 1}, [18] = {U16, AT(u16[2]) 1, 0, 1},
    [19] = {I32, AT(i32[0]) 1, 1, 1}, [20] = {I32, AT(i32[1]) 1, 1, 1}, [21] = {I32, AT(i32[2]) 1, 0, 1},
    [22] = {U32, AT(u32v[0]) 1, 1, 1}, [23] = {U32, AT(u32v[1]) 1, 1, 1}, [24] = {U32, AT(u32v[2]) 1, 0, 1},
    [25] = {I64, AT(i64[0]) 1, 1, 1}, [26] = {I64, AT(i64[1]) 1, 1, 1}, [27] = {I64, AT(i64[2]) 1, 0, 1},
    [28] = {U64, AT(u64v[0]) 1, 1, 1}, [29] = {U64, AT(u64v[1]) 1, 1, 1}, [30] = {U64, AT(u64v[2]) 1, 0, 1},
    [31] = {BOOL, AT(pb) 1, 1, 1}, [32] = {BOOL, AT(ub) 1, 1, 1}, [33] = {BOOL, AT(yb) 1, 0, 1},
    [34] = {ENUM, AT(mode) 1, 1, 1}, [35] = {ENUM, AT(umode) 1, 1, 1}, [36] = {ENUM, AT(ymode) 1, 0, 1},
    [37] = {STR, AT(label) 1, 1, 1}, [38] = {BIN, AT(blob) 1, 1, 1},
    [39] = {I32, AT(label_len) 1, 0, 1}, [40] = {I32, AT(blob_sum) 1, 0, 1},
    [41] = {F64, AT(k) 3, 1, 1}, [42] = {F64, AT(ua) 3, 1, 1}, [43] = {F64, AT(ya) 3, 0, 1}, [44] = {F64, AT(m) 6, 0, 1},
    [45] = {U64, AT(n) 1, 1, 1}, [46] = {F64, AT(w) 0, 0, 1},
    [47] = {F64, AT(event_time) 1, 1, 1}, [48] = {F64, AT(stop_time) 1, 1, 1},
    [49] = {I32, AT(events) 1, 0, 1}, [50] = {F64, AT(h_out) 1, 0, 1}, [51] = {BOOL, AT(mode_used) 1, 0, 1},
};
#define N_VARS (sizeof VARS / sizeof VARS[0])
static const size_t SIZE[] = {8, 4, 1, 1, 2, 2, 4, 4, 8, 8, sizeof(bool), 8};

static void say(P *p, fmi3Status status, const char *fmt, ...)
{
    char text[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    if (p->log) p->log(p->env, status, "logError", text);
}

static void compute(P *p)
{
    const double t = p->time;
    const int64_t s = p->steps;
    p->y64 = p->gain * p->u64 + t;
    p->y32 = p->p32 * p->u32;
    p->i8[2] = (int8_t)(p->i8[1] + p->i8[0] + s);
    p->u8[2] = (uint8_t)(p->u8[1] + p->u8[0] + s);
    p->i16[2] = (int16_t)(p->i16[1] + p->i16[0] + s);
    p->u16[2] = (uint16_t)(p->u16[1] + p->u16[0] + s);
    p->i32[2] = (int32_t)((uint32_t)p->i32[1] + (uint32_t)p->i32[0] + (uint32_t)s);
    p->u32v[2] = p->u32v[1] + p->u32v[0] + (uint32_t)s;
    p->i64[2] = (int64_t)((uint64_t)p->i64[1] + (uint64_t)p->i64[0] + (uint64_t)s);
    p->u64v[2] = p->u64v[1] + p->u64v[0] + (uint64_t)s;
    p->yb = (p->ub != p->pb) != (bool)(s & 1);
    p->ymode = p->umode ? p->umode : p->mode;
    p->label_len = (int32_t)strlen(p->label);
    p->blob_sum = 0;
    for (size_t i = 0; i < p->blob_n; ++i) p->blob_sum += p->blob[i];
    for (int i = 0; i < 3; ++i) p->ya[i] = p->k[i] * p->ua[i];
    for (int i = 0; i < 2; ++i)
        for (int j = 0; j < 3; ++j) p->m[3 * i + j] = 10.0 * (i + 1) + (j + 1) + t;
    for (uint64_t i = 0; i < p->n && i < MAX_W; ++i) p->w[i] = (double)(i + 1) * t;
}

static size_t count(const P *p, const Var *v) { return v->count ? v->count : (size_t)p->n; }

/* The elements of the variables vr[0..nvr) of `kind`, n_values in all: copied out of
   (get) or into (set) the instance. */
static fmi3Status transfer(P *p, const char *call, int kind, const fmi3ValueReference vr[], size_t nvr, void *values,
                           size_t n_values, int set)
{
    size_t at = 0;
    if (!set) compute(p);
    for (size_t i = 0; i < nvr; ++i) {
        const Var *v = vr[i] < N_VARS && VARS[vr[i]].exists ? &VARS[vr[i]] : NULL;
        if (!v || v->kind != kind || (set && !v->settable)) {
            say(p, fmi3Error, "%s: value reference %u is no variable of that type%s", call, (unsigned)vr[i],
                set ? ", or not settable" : "");
            return fmi3Error;
        }
        if (set && vr[i] == 45 && !p->configuring) {
            say(p, fmi3Error, "%s: the structural parameter n is set in Configuration Mode only", call);
            return fmi3Error;
        }
        const size_t k = count(p, v);
        if (at + k > n_values) break;
        char *field = (char *)p + v->offset, *data = (char *)values + at * SIZE[kind];
        if (set) memcpy(field, data, k * SIZE[kind]);
        else memcpy(data, field, k * SIZE[kind]);
        at += k;
    }
    if (at != n_values) {
        say(p, fmi3Error, "%s: nValues is %zu, the variables have %zu elements", call, n_values, at);
        return fmi3Error;
    }
    if (set && p->n > MAX_W) {
        say(p, fmi3Error, "%s: n must be at most %d", call, MAX_W);
        return fmi3Error;
    }
    return fmi3OK;
}

#define ACCESSORS(Name, T, K)                                                                                     \
fmi3Status fmi3Get##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, T v[], size_t nv)             \
{ return transfer(c, "fmi3Get" #Name, K, vr, nvr, v, nv, 0); }                                                    \
fmi3Status fmi3Set##Name(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const T v[], size_t nv)       \
{ return transfer(c, "fmi3Set" #Name, K, vr, nvr, (void *)v, nv, 1); }
ACCESSORS(Float64, fmi3Float64, F64)
ACCESSORS(Float32, fmi3Float32, F32)
ACCESSORS(Int8, fmi3Int8, I8)
ACCESSORS(UInt8, fmi3UInt8, U8)
ACCESSORS(Int16, fmi3Int16, I16)
ACCESSORS(UInt16, fmi3UInt16, U16)
ACCESSORS(Int32, fmi3Int32, I32)
ACCESSORS(UInt32, fmi3UInt32, U32)
ACCESSORS(Boolean, fmi3Boolean, BOOL)

/* Int64 serves the Int64 variables and the Enumerations (FMI 3.0 gets and sets them so). */
fmi3Status fmi3GetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Int64 v[], size_t nv)
{
    for (size_t i = 0; i < nvr; ++i) {
        const int kind = vr[i] < N_VARS && VARS[vr[i]].kind == ENUM ? ENUM : I64;
        fmi3Status s = transfer(c, "fmi3GetInt64", kind, &vr[i], 1, &v[i], 1, 0);
        if (s != fmi3OK) return s;
    }
    return nv == nvr ? fmi3OK : fmi3Error;
}
fmi3Status fmi3SetInt64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Int64 v[], size_t nv)
{
    for (size_t i = 0; i < nvr; ++i) {
        const int kind = vr[i] < N_VARS && VARS[vr[i]].kind == ENUM ? ENUM : I64;
        fmi3Status s = transfer(c, "fmi3SetInt64", kind, &vr[i], 1, (void *)&v[i], 1, 1);
        if (s != fmi3OK) return s;
    }
    return nv == nvr ? fmi3OK : fmi3Error;
}
ACCESSORS(UInt64, fmi3UInt64, U64)

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String v[], size_t nv)
{
    P *p = c;
    if (nvr != nv || (nvr && vr[0] != 37) || nvr > 1) return fmi3Error;
    if (nvr) v[0] = p->label;
    return fmi3OK;
}
fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String v[], size_t nv)
{
    P *p = c;
    if (nvr != nv || (nvr && vr[0] != 37) || nvr > 1) return fmi3Error;
    if (nvr) snprintf(p->label, sizeof p->label, "%s", v[0]);
    return fmi3OK;
}
fmi3Status fmi3GetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, size_t sizes[], fmi3Binary v[],
                         size_t nv)
{
    P *p = c;
    if (nvr != nv || (nvr && vr[0] != 38) || nvr > 1) return fmi3Error;
    if (nvr) { v[0] = p->blob; sizes[0] = p->blob_n; }
    return fmi3OK;
}
fmi3Status fmi3SetBinary(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const size_t sizes[],
                         const fmi3Binary v[], size_t nv)
{
    P *p = c;
    if (nvr != nv || (nvr && vr[0] != 38) || nvr > 1 || (nvr && sizes[0] > sizeof p->blob)) return fmi3Error;
    if (nvr) { memcpy(p->blob, v[0], sizes[0]); p->blob_n = sizes[0]; }
    return fmi3OK;
}

static void defaults(P *p)
{
    p->gain = 2.0; p->p32 = 0.5f;
    p->i8[0] = -3; p->u8[0] = 250; p->i16[0] = -300; p->u16[0] = 65530;
    p->i32[0] = -70000; p->u32v[0] = 4000000000u;
    p->i64[0] = INT64_C(9007199254740993); p->u64v[0] = UINT64_C(18446744073709551610);
    p->pb = true; p->mode = 2;
    snprintf(p->label, sizeof p->label, "probe");
    p->blob[0] = 0x0a; p->blob[1] = 0x0b; p->blob_n = 2;
    p->k[0] = 1; p->k[1] = 2; p->k[2] = 3;
    p->n = 4;
    p->event_time = -1; p->stop_time = -1;
}

const char *fmi3GetVersion(void) { return fmi3Version; }
fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean on, size_t n, const fmi3String cats[])
{ UNUSED3(c, on, n); (void)cats; return fmi3OK; }

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resources, fmi3Boolean visible,
                                         fmi3Boolean logging, fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference required[], size_t n_required,
                                         fmi3InstanceEnvironment env, fmi3LogMessageCallback log,
                                         fmi3IntermediateUpdateCallback update)
{
    UNUSED3(name, token, resources); UNUSED3(visible, logging, required); UNUSED3(n_required, update, 0);
    P *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->log = log; p->env = env;
    p->event_mode = eventModeUsed; p->early_allowed = earlyReturnAllowed; p->mode_used = eventModeUsed;
    defaults(p);
    return p;
}
void fmi3FreeInstance(fmi3Instance c) { free(c); }

fmi3Status fmi3EnterConfigurationMode(fmi3Instance c) { ((P *)c)->configuring = 1; return fmi3OK; }
fmi3Status fmi3ExitConfigurationMode(fmi3Instance c) { ((P *)c)->configuring = 0; return fmi3OK; }

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    UNUSED3(toleranceDefined, tolerance, stopTimeDefined); (void)stopTime;
    P *p = c;
    p->time = startTime;
    p->initializing = 1;
    return fmi3OK;
}
fmi3Status fmi3ExitInitializationMode(fmi3Instance c) { ((P *)c)->initializing = 0; return fmi3OK; }
fmi3Status fmi3EnterEventMode(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3EnterStepMode(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3Terminate(fmi3Instance c) { (void)c; return fmi3OK; }
fmi3Status fmi3Reset(fmi3Instance c)
{
    P *p = c;
    fmi3LogMessageCallback log = p->log;
    fmi3InstanceEnvironment env = p->env;
    int event_mode = p->event_mode, early = p->early_allowed;
    memset(p, 0, sizeof *p);
    p->log = log; p->env = env; p->event_mode = event_mode; p->early_allowed = early; p->mode_used = event_mode;
    defaults(p);
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance c, fmi3Boolean *needUpdate, fmi3Boolean *terminate,
                                    fmi3Boolean *nominalsChanged, fmi3Boolean *valuesChanged,
                                    fmi3Boolean *nextDefined, fmi3Float64 *next)
{
    P *p = c;
    if (p->pending) { p->events += 1; p->pending = false; }
    *needUpdate = false; *terminate = false; *nominalsChanged = false; *valuesChanged = false;
    *nextDefined = p->event_time >= 0 && !p->event_done;
    *next = p->event_time;
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetPrior,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    P *p = c;
    (void)noSetPrior;
    double end = t + h;
    *eventHandlingNeeded = false; *terminateSimulation = false; *earlyReturn = false;
    if (p->event_time >= 0 && !p->event_done && t < p->event_time && p->event_time <= end) {
        p->event_done = true;
        if (p->early_allowed && p->event_time < end) { end = p->event_time; *earlyReturn = true; }
        if (p->event_mode) { p->pending = true; *eventHandlingNeeded = true; }
        else p->events += 1;
    }
    p->h_out = h;
    p->time = end;
    p->steps += 1;
    if (p->stop_time >= 0 && end >= p->stop_time) *terminateSimulation = true;
    *lastSuccessfulTime = end;
    return fmi3OK;
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *s) { UNUSED3(c, s, 0); return fmi3Error; }
fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState s) { UNUSED3(c, s, 0); return fmi3Error; }
fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *s) { UNUSED3(c, s, 0); return fmi3Error; }
fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState s, size_t *n) { UNUSED3(c, s, n); return fmi3Error; }
fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState s, fmi3Byte b[], size_t n)
{ UNUSED3(c, s, b); (void)n; return fmi3Error; }
fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte b[], size_t n, fmi3FMUState *s)
{ UNUSED3(c, b, n); (void)s; return fmi3Error; }
