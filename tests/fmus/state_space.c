/* StateSpace: a linear time-invariant FMI 2.0 co-simulation FMU written for the tests,
   standing in for a model of another tool (nothing of this project's models in it):

     x' = A x + B u,   y = C x + D u,   x(0) = x0

   with up to MAX states, inputs and outputs. tests/state_space.py writes, per build,
   the model description and state_space_defaults.h: the sizes NX, NU, NY and the
   start values of the matrices (what an instance has before any parameter is set).
   A step of h holds u and integrates with classical Runge-Kutta in substeps of at
   most 1e-4 s. Real value references: A[i,j] at (i-1)*MAX+(j-1), B at BASE_B + ...,
   C at BASE_C + ..., D at BASE_D + ..., x0 at BASE_X0, u at BASE_U, y at BASE_Y. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "fmi2_unsupported.h"

#define MAX 9
enum { BASE_A = 0, BASE_B = MAX * MAX, BASE_C = 2 * MAX * MAX, BASE_D = 3 * MAX * MAX, BASE_X0 = 4 * MAX * MAX,
       BASE_U = BASE_X0 + MAX, BASE_Y = BASE_U + MAX, N_REAL = BASE_Y + MAX };

#include "state_space_defaults.h" /* NX, NU, NY, DEFAULTS[] = {value reference, start} */

typedef struct {
    fmi2Real r[N_REAL];
    fmi2Real x[MAX], time;
    int initializing;
} Model;

#define A(m, i, j) (m)->r[BASE_A + (i) * MAX + (j)]
#define B(m, i, j) (m)->r[BASE_B + (i) * MAX + (j)]
#define C(m, i, j) (m)->r[BASE_C + (i) * MAX + (j)]
#define D(m, i, j) (m)->r[BASE_D + (i) * MAX + (j)]

static void outputs(Model *m)
{
    for (int i = 0; i < NY; i++) {
        fmi2Real y = 0.0;
        for (int j = 0; j < NX; j++) y += C(m, i, j) * m->x[j];
        for (int j = 0; j < NU; j++) y += D(m, i, j) * m->r[BASE_U + j];
        m->r[BASE_Y + i] = y;
    }
}

static void derivative(const Model *m, const fmi2Real *x, fmi2Real *dx)
{
    for (int i = 0; i < NX; i++) {
        fmi2Real d = 0.0;
        for (int j = 0; j < NX; j++) d += A(m, i, j) * x[j];
        for (int j = 0; j < NU; j++) d += B(m, i, j) * m->r[BASE_U + j];
        dx[i] = d;
    }
}

static void rk4(Model *m, fmi2Real h)
{
    fmi2Real k1[MAX], k2[MAX], k3[MAX], k4[MAX], s[MAX];
    int n = NX;
    derivative(m, m->x, k1);
    for (int i = 0; i < n; i++) s[i] = m->x[i] + 0.5 * h * k1[i];
    derivative(m, s, k2);
    for (int i = 0; i < n; i++) s[i] = m->x[i] + 0.5 * h * k2[i];
    derivative(m, s, k3);
    for (int i = 0; i < n; i++) s[i] = m->x[i] + h * k3[i];
    derivative(m, s, k4);
    for (int i = 0; i < n; i++) m->x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *cb, fmi2Boolean visible, fmi2Boolean logging)
{
    (void)name; (void)guid; (void)resources; (void)cb; (void)visible; (void)logging;
    Model *m = type == fmi2CoSimulation ? calloc(1, sizeof(Model)) : NULL;
    if (m) for (size_t k = 0; k < sizeof DEFAULTS / sizeof DEFAULTS[0]; k++) m->r[DEFAULTS[k].vr] = DEFAULTS[k].start;
    return m;
}

void fmi2FreeInstance(fmi2Component c) { free(c); }

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop)
{
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Model *)c)->time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ((Model *)c)->initializing = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Model *m = c;
    memcpy(m->x, &m->r[BASE_X0], sizeof m->x);
    m->initializing = 0;
    outputs(m);
    return fmi2OK;
}


fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    Model *m = c;
    (void)noSetPrior;
    int n = (int)ceil(h / 1e-4 - 1e-9);
    for (int k = 0; k < n; k++) rk4(m, h / n);
    m->time = t + h;
    outputs(m);
    return fmi2OK;
}


fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real v[])
{
    Model *m = c;
    if (m->initializing) memcpy(m->x, &m->r[BASE_X0], sizeof m->x);
    outputs(m); /* y follows the inputs set since the step (y depends on u through D) */
    for (size_t k = 0; k < nvr; k++) { if (vr[k] >= N_REAL) return fmi2Error; v[k] = m->r[vr[k]]; }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real v[])
{
    Model *m = c;
    for (size_t k = 0; k < nvr; k++) { if (vr[k] >= N_REAL) return fmi2Error; m->r[vr[k]] = v[k]; }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer v[])
{ (void)c; (void)vr; (void)v; return nvr ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer v[])
{ (void)c; (void)vr; (void)v; return nvr ? fmi2Error : fmi2OK; }

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean v[])
{ (void)c; (void)vr; (void)v; return nvr ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean v[])
{ (void)c; (void)vr; (void)v; return nvr ? fmi2Error : fmi2OK; }
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String v[])
{ (void)c; (void)vr; (void)v; return nvr ? fmi2Error : fmi2OK; }
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String v[])
{ (void)c; (void)vr; (void)v; return nvr ? fmi2Error : fmi2OK; }

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{
    if (k != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Model *)c)->time;
    return fmi2OK;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)
{
    (void)c;
    if (k != fmi2Terminated) return fmi2Discard;
    *v = fmi2False;
    return fmi2OK;
}
