/*
 * OperatorC: the human operator of teleopmodels/operator.py in C, the twin of the
 * pythonfmu Operator (same variables and value references, see operator.xml).
 *
 * Up to 8 pulses: pulse i holds the force (Fx[i], Fy[i]) on [start[i], end[i]); a slot
 * with end <= start is unused. F is the sum over the pulses whose window holds t, in
 * slot order; next_event_time is the first edge strictly after t (inf: none). A step
 * that ends within EVENT_SNAP of the announced edge ends exactly on it.
 */
#include <math.h>

#include "fmu_common.h"

#define SLOTS 8
/* Value references: start[i], end[i], Fx[i], Fy[i] at 4 (i - 1) + 0..3, then the outputs. */
enum { VR_F1 = 4 * SLOTS, VR_F2, VR_NEXT, N_VR };
/* teleopmodels.fmi.EVENT_SNAP (s) */
#define EVENT_SNAP 1e-10

typedef struct {
    double r[N_VR];
    double start_time;
    int initializing;
} State;

typedef struct {
    State s;
    Host host;
} Operator;

static const char *const NAMES[N_VR] = {
    "start[1]", "end[1]", "Fx[1]", "Fy[1]", "start[2]", "end[2]", "Fx[2]", "Fy[2]",
    "start[3]", "end[3]", "Fx[3]", "Fy[3]", "start[4]", "end[4]", "Fx[4]", "Fy[4]",
    "start[5]", "end[5]", "Fx[5]", "Fy[5]", "start[6]", "end[6]", "Fx[6]", "Fy[6]",
    "start[7]", "end[7]", "Fx[7]", "Fy[7]", "start[8]", "end[8]", "Fx[8]", "Fy[8]",
    "F[1]", "F[2]", "next_event_time"};

/* pulse_force and next_edge of teleopmodels/operator.py, at time t. */
static void publish(State *s, double t)
{
    double fx = 0.0, fy = 0.0, next = INFINITY;
    for (int i = 0; i < SLOTS; i++) {
        const double *p = &s->r[4 * i]; /* start, end, Fx, Fy */
        if (!(p[1] > p[0])) continue;
        if (p[0] <= t && t < p[1]) {
            fx += p[2];
            fy += p[3];
        }
        if (p[0] > t && p[0] < next) next = p[0];
        if (p[1] > t && p[1] < next) next = p[1];
    }
    s->r[VR_F1] = fx;
    s->r[VR_F2] = fy;
    s->r[VR_NEXT] = next;
}

static void defaults(State *s)
{
    static const double paper[8] = {10.0, 12.0, 0.0, 30.0, 20.0, 22.0, 0.0, 40.0}; /* PAPER_PULSES */
    memset(s, 0, sizeof *s);
    memcpy(s->r, paper, sizeof paper);
}

FMU_COMMON_FUNCTIONS
FMU_NO_STRINGS
FMU_NONE_OF(Integer, Operator, NAMES, N_VR)
FMU_NONE_OF(Boolean, Operator, NAMES, N_VR)
FMU_STATE_FUNCTIONS(Operator, State, s)

static void on_instantiate(Operator *o) { defaults(&o->s); }

FMU_INSTANCE_FUNCTIONS(Operator, "OperatorC", on_instantiate)

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop)
{
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Operator *)c)->s.start_time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ((Operator *)c)->s.initializing = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    State *s = &((Operator *)c)->s;
    publish(s, s->start_time);
    s->initializing = 0;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c)
{
    defaults(&((Operator *)c)->s);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Operator *o = c;
    if (o->s.initializing) publish(&o->s, o->s.start_time); /* the outputs follow the parameters set so far */
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VR) return refuse_access(&o->host, "fmi2GetReal", vr[i], NAMES, N_VR);
        v[i] = o->s.r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Operator *o = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= VR_F1) return refuse_access(&o->host, "fmi2SetReal", vr[i], NAMES, N_VR);
        o->s.r[vr[i]] = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    State *s = &((Operator *)c)->s;
    (void)noSetPrior;
    double end = t + h, next = s->r[VR_NEXT];
    publish(s, fabs(end - next) <= EVENT_SNAP ? next : end); /* snap_to_event */
    return fmi2OK;
}
