/*
 * EnvironmentC: the slave's environment of teleopmodels/environment.py in C, the twin
 * of the pythonfmu Environment (same variables and value references, see
 * environment.xml). Free space unless `wall`: then the half-plane n . x >= c pushes
 * the tip with F = -max(0, k p + b p') n, p = n . x - c the penetration (n made a
 * unit vector by sqrt(n1 n1 + n2 n2), as the Python model does). Direct feedthrough:
 * the outputs follow the joint state as set.
 */
#include <math.h>

#include "fmu_common.h"

/* Real value references (the Boolean `wall` is Boolean value reference 0). */
enum { VR_N1 = 1, VR_N2, VR_C, VR_K, VR_B, VR_L1, VR_L2, VR_Q1, VR_Q2, VR_DQ1, VR_DQ2, VR_F1, VR_F2, N_VR };

typedef struct {
    double r[N_VR];
    int wall, initializing;
} State;

typedef struct {
    State s;
    Host host;
} Environment;

static const char *const NAMES[N_VR] = {
    "wall", "n[1]", "n[2]", "c", "k", "b", "l1", "l2", "q[1]", "q[2]", "dq[1]", "dq[2]", "F[1]", "F[2]"};

/* wall_force of teleopmodels/environment.py, term by term in its order. */
static void publish(State *s)
{
    const double *r = s->r;
    s->r[VR_F1] = s->r[VR_F2] = 0.0;
    if (!s->wall) return;
    double nn = sqrt(r[VR_N1] * r[VR_N1] + r[VR_N2] * r[VR_N2]);
    double n1 = r[VR_N1] / nn, n2 = r[VR_N2] / nn;
    double l1 = r[VR_L1], l2 = r[VR_L2], q1 = r[VR_Q1], q2 = r[VR_Q2];
    double x = l1 * cos(q1) + l2 * cos(q1 + q2), y = l1 * sin(q1) + l2 * sin(q1 + q2);
    double pen = n1 * x + n2 * y - r[VR_C];
    if (pen <= 0.0) return;
    double s1 = sin(q1), c1 = cos(q1), s12 = sin(q1 + q2), c12 = cos(q1 + q2);
    double j11 = -l1 * s1 - l2 * s12, j12 = -l2 * s12, j21 = l1 * c1 + l2 * c12, j22 = l2 * c12;
    double vx = j11 * r[VR_DQ1] + j12 * r[VR_DQ2], vy = j21 * r[VR_DQ1] + j22 * r[VR_DQ2];
    double push = r[VR_K] * pen + r[VR_B] * (n1 * vx + n2 * vy);
    if (!(push > 0.0)) push = 0.0;  /* max(0.0, push) */
    s->r[VR_F1] = -push * n1;
    s->r[VR_F2] = -push * n2;
}

static void defaults(State *s)
{
    memset(s, 0, sizeof *s);
    s->r[VR_N1] = 1.0; s->r[VR_C] = 1.2; s->r[VR_K] = 1000.0; s->r[VR_B] = 10.0;
    s->r[VR_L1] = 0.87; s->r[VR_L2] = 0.76;
}

/* The parameter checks of the pythonfmu Environment, same names and conditions. */
static int parameters_in_range(Environment *e)
{
    const double *r = e->s.r;
    if (!(r[VR_K] >= 0.0)) return refuse(&e->host, "k", "0 or more", r[VR_K]);
    if (!(r[VR_B] >= 0.0)) return refuse(&e->host, "b", "0 or more", r[VR_B]);
    if (!(r[VR_L1] > 0.0)) return refuse(&e->host, "l1", "positive", r[VR_L1]);
    if (!(r[VR_L2] > 0.0)) return refuse(&e->host, "l2", "positive", r[VR_L2]);
    return 1;
}

FMU_COMMON_FUNCTIONS
FMU_NO_STRINGS
FMU_NONE_OF(Integer, Environment, NAMES, N_VR)
FMU_STATE_FUNCTIONS(Environment, State, s)

static void on_instantiate(Environment *e) { defaults(&e->s); }

FMU_INSTANCE_FUNCTIONS(Environment, "EnvironmentC", on_instantiate)

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop)
{
    (void)c; (void)tolDef; (void)tol; (void)start; (void)stopDef; (void)stop;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ((Environment *)c)->s.initializing = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Environment *e = c;
    if (!parameters_in_range(e)) return fmi2Error;
    publish(&e->s);
    e->s.initializing = 0;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c)
{
    defaults(&((Environment *)c)->s);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Environment *e = c;
    if (e->s.initializing) publish(&e->s); /* the outputs follow the inputs set so far */
    for (size_t i = 0; i < n; i++) {
        if (vr[i] < VR_N1 || vr[i] >= N_VR) return refuse_access(&e->host, "fmi2GetReal", vr[i], NAMES, N_VR);
        v[i] = e->s.r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Environment *e = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] < VR_N1 || vr[i] >= VR_F1) return refuse_access(&e->host, "fmi2SetReal", vr[i], NAMES, N_VR);
        e->s.r[vr[i]] = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{
    Environment *e = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return refuse_access(&e->host, "fmi2GetBoolean", vr[i], NAMES, N_VR);
        v[i] = e->s.wall;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{
    Environment *e = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0) return refuse_access(&e->host, "fmi2SetBoolean", vr[i], NAMES, N_VR);
        e->s.wall = v[i] != 0;
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    (void)t; (void)h; (void)noSetPrior;
    publish(&((Environment *)c)->s);
    return fmi2OK;
}
