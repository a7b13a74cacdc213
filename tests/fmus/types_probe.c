/* TypesProbe: a small FMI 2.0 co-simulation FMU written for the tests, standing in
   for a model exported by another tool. It has a variable of every type as
   parameter, input and output, an output with a start value (initial="exact"), can
   end its own simulation, reports the tolerance it was given, and can insist on a
   fixed step. Behaviour (value references per type, see types_probe.py):

     y_real = gain * u            y_int = k_in + offset         y_bool = b_in xor invert
     y_enum = e_in, or choice when e_in is 0                     label  = tag
     h      = h(0) - t            count = steps done            even   = count is even
     tolerance_used = the tolerance of fmi2SetupExperiment (0: none given)
     step_seen      = the last communication step size

   With end_time > 0, the step that would pass end_time returns fmi2Discard and the
   FMU reports fmi2Terminated, its last successful time end_time. With
   requires_tolerance, fmi2ExitInitializationMode fails when no tolerance was given.
   With fixed_step > 0, a step of another size is an error. With fault = 1, 2 or 3 the
   first step that ends after fault_time segfaults, never returns, or calls exit(0):
   a model that crashes, hangs or ends its host (a hang first creates the file named
   by the environment variable TYPES_PROBE_HUNG, if set: the tests know it began). With fault = 4 it steps well and the
   process aborts at its exit (an atexit handler calling abort): the heap corruption
   that pythonfmu 0.7.0 can leave to a process's exit, after the run has ended. */
#define _GNU_SOURCE /* dladdr */
#include <dlfcn.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"
#include "fmi2_unsupported.h"

enum { R_GAIN, R_U, R_Y, R_H, R_END, R_TOL, R_STEP, R_FIXED, R_FAULT_TIME, N_REAL };
enum { I_OFFSET, I_K, I_Y, I_COUNT, I_CHOICE, I_E, I_YENUM, I_FAULT, N_INT };
enum { FAULT_NONE, FAULT_SEGFAULT, FAULT_HANG, FAULT_EXIT, FAULT_ABORT_AT_EXIT };

static void abort_now(void) { abort(); }

/* Abort at the process's exit: this library stays loaded (a host's dlclose would run
   its atexit handlers at once), and its handler aborts. */
static void abort_at_exit(void)
{
    Dl_info info;
    if (dladdr((void *)abort_now, &info) && info.dli_fname) dlopen(info.dli_fname, RTLD_NOW | RTLD_NODELETE);
    atexit(abort_now);
}
/* Never return; first create the file $TYPES_PROBE_HUNG names, if any. */
static void hang(void)
{
    const char *mark = getenv("TYPES_PROBE_HUNG");
    FILE *f = mark ? fopen(mark, "w") : NULL;
    if (f) fclose(f);
    for (;;) pause();
}
enum { B_INVERT, B_IN, B_Y, B_EVEN, B_REQUIRES, N_BOOL };
enum { S_TAG, S_LABEL, N_STRING };

typedef struct {
    fmi2Real r[N_REAL];
    fmi2Integer i[N_INT];
    fmi2Boolean b[N_BOOL];
    char s[N_STRING][64];
    fmi2Real time, h0;
    int terminated, tolerance_given, initializing;
    fmi2CallbackFunctions cb;
    char name[64];
} Probe;

static void say(Probe *p, fmi2Status status, const char *msg)
{
    if (p->cb.logger) p->cb.logger(p->cb.componentEnvironment, p->name, status, "logError", msg);
}

static void outputs(Probe *p)
{
    p->r[R_Y] = p->r[R_GAIN] * p->r[R_U];
    if (!p->initializing) p->r[R_H] = p->h0 - p->time;  /* in initialization h is its start value */
    p->i[I_Y] = p->i[I_K] + p->i[I_OFFSET];
    p->i[I_YENUM] = p->i[I_E] != 0 ? p->i[I_E] : p->i[I_CHOICE];
    p->b[B_Y] = (p->b[B_IN] != 0) != (p->b[B_INVERT] != 0);
    p->b[B_EVEN] = p->i[I_COUNT] % 2 == 0;
    strcpy(p->s[S_LABEL], p->s[S_TAG]);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging)
{
    (void)guid; (void)resources; (void)visible; (void)logging;
    if (type != fmi2CoSimulation) return NULL;
    Probe *p = calloc(1, sizeof *p);
    if (!p) return NULL;
    p->cb = *cb;
    snprintf(p->name, sizeof p->name, "%s", name ? name : "probe");
    p->r[R_GAIN] = 2.0; p->r[R_END] = -1.0; p->r[R_H] = 10.0;
    p->i[I_OFFSET] = 1; p->i[I_CHOICE] = 2;
    strcpy(p->s[S_TAG], "probe");
    return p;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop)
{
    Probe *p = c;
    (void)stopDef; (void)stop;
    p->tolerance_given = tolDef;
    p->r[R_TOL] = tolDef ? tol : 0.0;
    p->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ((Probe *)c)->initializing = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Probe *p = c;
    if (p->b[B_REQUIRES] && !p->tolerance_given) {
        say(p, fmi2Error, "this model needs a tolerance: fmi2SetupExperiment gave none");
        return fmi2Error;
    }
    p->h0 = p->r[R_H] + p->time;  /* h (initial="exact") is h at the start time */
    p->initializing = 0;
    outputs(p);
    return fmi2OK;
}


fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    Probe *p = c;
    (void)noSetPrior;
    if (p->terminated) return fmi2Error;
    if (p->r[R_FIXED] > 0.0 && fabs(h - p->r[R_FIXED]) > 1e-12) {
        say(p, fmi2Error, "this model steps only by its fixed_step");
        return fmi2Error;
    }
    if (p->r[R_END] > 0.0 && t + h > p->r[R_END] + 1e-12) {
        p->terminated = 1;
        p->time = p->r[R_END];
        return fmi2Discard;
    }
    if (p->i[I_FAULT] == FAULT_ABORT_AT_EXIT && p->i[I_COUNT] == 0) abort_at_exit();
    else if (p->i[I_FAULT] != FAULT_NONE && t + h > p->r[R_FAULT_TIME]) {
        if (p->i[I_FAULT] == FAULT_SEGFAULT) raise(SIGSEGV);
        if (p->i[I_FAULT] == FAULT_HANG) hang();
        if (p->i[I_FAULT] == FAULT_EXIT) exit(0);
    }
    p->time = t + h;
    p->r[R_STEP] = h;
    p->i[I_COUNT] += 1;
    outputs(p);
    return fmi2OK;
}


#define ACCESSORS(Type, ctype, field, n)                                                            \
fmi2Status fmi2Get##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, ctype v[])    \
{                                                                                                   \
    Probe *p = c;                                                                                   \
    if (p->initializing) outputs(p); /* outputs follow the inputs set so far */                     \
    for (size_t k = 0; k < nvr; k++) { if (vr[k] >= n) return fmi2Error; v[k] = p->field[vr[k]]; }  \
    return fmi2OK;                                                                                  \
}                                                                                                   \
fmi2Status fmi2Set##Type(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const ctype v[]) \
{                                                                                                   \
    Probe *p = c;                                                                                   \
    for (size_t k = 0; k < nvr; k++) { if (vr[k] >= n) return fmi2Error; p->field[vr[k]] = v[k]; }  \
    return fmi2OK;                                                                                  \
}
ACCESSORS(Real, fmi2Real, r, N_REAL)
ACCESSORS(Integer, fmi2Integer, i, N_INT)
ACCESSORS(Boolean, fmi2Boolean, b, N_BOOL)

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String v[])
{
    Probe *p = c;
    if (p->initializing) outputs(p);
    for (size_t k = 0; k < nvr; k++) { if (vr[k] >= N_STRING) return fmi2Error; v[k] = p->s[vr[k]]; }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String v[])
{
    Probe *p = c;
    for (size_t k = 0; k < nvr; k++) {
        if (vr[k] >= N_STRING) return fmi2Error;
        snprintf(p->s[vr[k]], sizeof p->s[vr[k]], "%s", v[k] ? v[k] : "");
    }
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{
    Probe *p = c;
    if (k != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = p->time;
    return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)
{
    Probe *p = c;
    if (k != fmi2Terminated) return fmi2Discard;
    *v = p->terminated;
    return fmi2OK;
}
