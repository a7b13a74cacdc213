/*
 * PdPlusDampingControllerC: the comparison law PD2 of teleopmodels/pd.py (pd_law, with
 * the sampling of teleopmodels/controller_fmi.py) in C, the twin of the pythonfmu
 * PdPlusDampingController (same variables and value references, see
 * pd_plus_damping_controller.xml). Every expression is evaluated in the Python
 * model's order, so the two agree to the bit. The law is stateless: s stays 0, W_norm
 * and omega_hat are constant 0 outputs; ddqr and the delay inputs are not used.
 */
#include <math.h>

#include "fmu_common.h"
#include "sampling.h"

/* Value references: every variable is a Real. */
enum {
    VR_Q1, VR_Q2, VR_DQ1, VR_DQ2, VR_QR1, VR_QR2, VR_DQR1, VR_DQR2, VR_DDQR1, VR_DDQR2,
    VR_DELAY, VR_DELAY_RATE, VR_DELAY_ACCEL,
    VR_TAU1, VR_TAU2, VR_E1, VR_E2, VR_S1, VR_S2, VR_W_NORM, VR_OMEGA_HAT,
    VR_SAMPLE_PERIOD, VR_NEXT_EVENT,
    VR_K1, VR_K2, VR_D1, VR_D2, VR_B1, VR_B2,
    VR_Z1, VR_Z2, VR_Z3, VR_Z4, VR_Z5, VR_G,
    N_VR
};

static const char *const NAMES[N_VR] = {
    "q[1]", "q[2]", "dq[1]", "dq[2]", "qr[1]", "qr[2]", "dqr[1]", "dqr[2]", "ddqr[1]", "ddqr[2]",
    "delay", "delay_rate", "delay_accel",
    "tau[1]", "tau[2]", "e[1]", "e[2]", "s[1]", "s[2]", "W_norm", "omega_hat",
    "sample_period", "next_event_time",
    "K[1]", "K[2]", "D[1]", "D[2]", "B[1]", "B[2]",
    "z_nom[1]", "z_nom[2]", "z_nom[3]", "z_nom[4]", "z_nom[5]", "g"};

typedef struct {
    double r[N_VR];
    int initializing;
    double start_time;
    Sampling sampling;
} State;

typedef struct {
    State s;
    Host host;
} Controller;

/* pd_law: G0 from arm.gravity, then joint_pd, term by term from the left */
static void evaluate(State *s)
{
    double *r = s->r;
    const double q1 = r[VR_Q1], q2 = r[VR_Q2];
    const double *z = &r[VR_Z1];
    const double g12 = z[4] * r[VR_G] * cos(q1 + q2);
    const double g0[2] = {z[3] * r[VR_G] * cos(q1) + g12, g12};
    for (int j = 0; j < 2; j++) {
        const double e = r[VR_Q1 + j] - r[VR_QR1 + j], v = r[VR_DQ1 + j];
        r[VR_TAU1 + j] = g0[j] - r[VR_K1 + j] * e - r[VR_D1 + j] * (v - r[VR_DQR1 + j]) - r[VR_B1 + j] * v;
        r[VR_E1 + j] = e;
    }
}

static void defaults(State *s)
{
    static const double start[N_VR] = {
        [VR_K1] = 40.0, [VR_K2] = 40.0, [VR_D1] = 4.0, [VR_D2] = 4.0, [VR_B1] = 10.0, [VR_B2] = 10.0,
        [VR_Z1] = 2.5, [VR_Z2] = 0.7, [VR_Z3] = 0.8, [VR_Z4] = 3.0, [VR_Z5] = 0.8, [VR_G] = 9.8};
    memset(s, 0, sizeof *s);
    memcpy(s->r, start, sizeof start);
    s->r[VR_NEXT_EVENT] = INFINITY;
}

/* PdFace.initialize: the gains' checks in its order (K, B, D), with its words, then
   ControllerFace.start_sampling and the outputs at the start time */
static int initialize(Controller *c)
{
    State *s = &c->s;
    static const int gains[] = {VR_K1, VR_K2, VR_B1, VR_B2, VR_D1, VR_D2};
    for (size_t i = 0; i < sizeof gains / sizeof *gains; i++)
        if (!(s->r[gains[i]] >= 0.0)) return refuse(&c->host, NAMES[gains[i]], "0 or more", s->r[gains[i]]);
    if (!(s->r[VR_SAMPLE_PERIOD] >= 0.0))
        return refuse(&c->host, "sample_period", "0 or more", s->r[VR_SAMPLE_PERIOD]);
    s->r[VR_NEXT_EVENT] = sampling_start(&s->sampling, s->r[VR_SAMPLE_PERIOD], s->start_time);
    evaluate(s);
    return 1;
}

FMU_COMMON_FUNCTIONS
FMU_NO_STRINGS
FMU_NONE_OF(Boolean, Controller, NAMES, N_VR)
FMU_NONE_OF(Integer, Controller, NAMES, N_VR)
FMU_STATE_FUNCTIONS(Controller, State, s)

static void on_instantiate(Controller *c) { defaults(&c->s); }

FMU_INSTANCE_FUNCTIONS(Controller, "PdPlusDampingControllerC", on_instantiate)

FMU_LIFECYCLE_FUNCTIONS(Controller, initialize, defaults)

static int readable(fmi2ValueReference k) { return k < N_VR; }
/* the inputs and the parameters */
static int settable(fmi2ValueReference k) { return k <= VR_DELAY_ACCEL || k == VR_SAMPLE_PERIOD || (k >= VR_K1 && k < N_VR); }

FMU_REAL_FUNCTIONS(Controller, initialize, readable, settable, NAMES, N_VR)

/* PdFace.do_step: the law evaluated at each sample instant, held in between */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    (void)noSetPrior;
    State *s = &((Controller *)c)->s;
    if (sampling_due(&s->sampling, t + h, &s->r[VR_NEXT_EVENT])) evaluate(s);
    return fmi2OK;
}
