/*
 * NtsmControllerC: the proposed law of teleopmodels/ntsm.py (eqs. 10-20, with
 * teleopmodels/sliding.py and the sampling of teleopmodels/controller_fmi.py) in C,
 * the twin of the pythonfmu NtsmController (same variables and value references, see
 * ntsm_controller.xml). Every expression is evaluated in the Python model's order, so
 * the two agree to the bit. One difference: at most RBF_MAX RBF nodes (the state is
 * one fixed struct, so FMU state is a plain copy).
 */
#include <math.h>

#include "fmu_common.h"
#include "sampling.h"

#define RBF_MAX 64

/* Value references: Reals, except the Integers rbf_nodes (40) and ddqr_source (44). */
enum {
    VR_Q1, VR_Q2, VR_DQ1, VR_DQ2, VR_QR1, VR_QR2, VR_DQR1, VR_DQR2, VR_DDQR1, VR_DDQR2,
    VR_DELAY, VR_DELAY_RATE, VR_DELAY_ACCEL,
    VR_TAU1, VR_TAU2, VR_E1, VR_E2, VR_S1, VR_S2, VR_W_NORM, VR_OMEGA_HAT,
    VR_SAMPLE_PERIOD, VR_NEXT_EVENT,
    VR_K1_1, VR_K1_2, VR_K2_1, VR_K2_2, VR_SIGMA, VR_GAMMA, VR_XI, VR_MU, VR_ETA, VR_DELTA, VR_S_EPS,
    VR_Z1, VR_Z2, VR_Z3, VR_Z4, VR_Z5, VR_G,
    VR_RBF_NODES, VR_RBF_C0, VR_RBF_DC, VR_RBF_B, VR_DDQR_SOURCE, VR_DDQR_FILTER,
    VR_LAM1, VR_LAM2, VR_ALPHA1, VR_ALPHA2, VR_BETA1, VR_BETA2, VR_R1, VR_R2,
    N_VR
};

enum { SOURCE_INPUT, SOURCE_LOW_PASS, SOURCE_FROM_VELOCITY, SOURCE_ZERO };

static const char *const NAMES[N_VR] = {
    "q[1]", "q[2]", "dq[1]", "dq[2]", "qr[1]", "qr[2]", "dqr[1]", "dqr[2]", "ddqr[1]", "ddqr[2]",
    "delay", "delay_rate", "delay_accel",
    "tau[1]", "tau[2]", "e[1]", "e[2]", "s[1]", "s[2]", "W_norm", "omega_hat",
    "sample_period", "next_event_time",
    "K1[1]", "K1[2]", "K2[1]", "K2[2]", "sigma", "Gamma", "xi", "mu", "eta", "delta", "s_eps",
    "z_nom[1]", "z_nom[2]", "z_nom[3]", "z_nom[4]", "z_nom[5]", "g",
    "rbf_nodes", "rbf_c0", "rbf_dc", "rbf_b", "ddqr_source", "ddqr_filter",
    "lam[1]", "lam[2]", "alpha[1]", "alpha[2]", "beta[1]", "beta[2]", "r1", "r2"};

/* teleopmodels.filters.FirstOrder */
typedef struct {
    double y, rate;
    int started;
} FirstOrder;

typedef struct {
    double r[N_VR];
    int nodes, source, initializing;
    double start_time;
    /* the law's states: int sig(e)^r2, W_hat (nodes x 2), omega_hat */
    double integral[2], W[RBF_MAX][2], omega;
    /* the last sample: e, s, phi; the fed-forward acceleration and its filters */
    double e[2], s[2], phi[RBF_MAX], ddqr[2], since_sample;
    FirstOrder filters[2];
    Sampling sampling;
} State;

typedef struct {
    State s;
    Host host;
} Controller;

/* sig(x)^r = |x|^r sign(x), 0 at 0 */
static double sig(double x, double r) { return x != 0.0 ? copysign(pow(fabs(x), r), x) : 0.0; }

static double norm2(double a, double b) { return sqrt(a * a + b * b); }

static void filter_update(FirstOrder *f, double dt, double u, double T)
{
    if (!f->started) {
        f->started = 1;
        f->y = u;
        return;
    }
    double g = dt > 0.0 ? -expm1(-dt / T) / dt : 1.0 / T;
    f->rate = g * (u - f->y);
    f->y += f->rate * dt;
}

/* SlidingModeFace._filter_accel */
static void filter_accel(State *s, double dt)
{
    const double *r = s->r;
    if (s->source == SOURCE_INPUT) {
        s->ddqr[0] = r[VR_DDQR1];
        s->ddqr[1] = r[VR_DDQR2];
    } else if (s->source == SOURCE_ZERO) {
        s->ddqr[0] = s->ddqr[1] = 0.0;
    } else {
        int low = s->source == SOURCE_LOW_PASS;
        for (int j = 0; j < 2; j++) {
            filter_update(&s->filters[j], dt, low ? r[VR_DDQR1 + j] : r[VR_DQR1 + j], r[VR_DDQR_FILTER]);
            s->ddqr[j] = low ? s->filters[j].y : s->filters[j].rate;
        }
    }
}

/* ntsm_law and sliding_torque, then ControllerFace.publish */
static void evaluate(State *s)
{
    double *r = s->r;
    const double q1 = r[VR_Q1], q2 = r[VR_Q2], dq1 = r[VR_DQ1], dq2 = r[VR_DQ2];
    const double one_m = 1.0 - r[VR_DELAY_RATE];
    const double e1 = q1 - r[VR_QR1], e2 = q2 - r[VR_QR2];
    const double de1 = dq1 - r[VR_DQR1] * one_m, de2 = dq2 - r[VR_DQR2] * one_m;
    const double ar1 = s->ddqr[0] * one_m * one_m - r[VR_DQR1] * r[VR_DELAY_ACCEL];
    const double ar2 = s->ddqr[1] * one_m * one_m - r[VR_DQR2] * r[VR_DELAY_ACCEL];
    const double r1 = r[VR_R1], r2 = r[VR_R2];
    const double s1 = de1 + r[VR_LAM1] * e1 + r[VR_ALPHA1] * sig(e1, r1) + r[VR_BETA1] * s->integral[0];
    const double s2 = de2 + r[VR_LAM2] * e2 + r[VR_ALPHA2] * sig(e2, r1) + r[VR_BETA2] * s->integral[1];
    const double a1 = ar1 - r[VR_LAM1] * de1 - r[VR_ALPHA1] * r1 * pow(fabs(e1), r1 - 1.0) * de1
                      - r[VR_BETA1] * sig(e1, r2);
    const double a2 = ar2 - r[VR_LAM2] * de2 - r[VR_ALPHA2] * r1 * pow(fabs(e2), r1 - 1.0) * de2
                      - r[VR_BETA2] * sig(e2, r2);
    const double v1 = dq1 - s1, v2 = dq2 - s2;
    /* the nominal model (teleopmodels.arm: inertia, coriolis, gravity) */
    const double *z = &r[VR_Z1];
    const double c2 = z[2] * cos(q2);
    const double m11 = z[0] + z[1] + 2.0 * c2, m12 = z[1] + c2, m22 = z[1];
    const double h = z[2] * sin(q2);
    const double c11 = -h * dq2, c12 = -h * (dq1 + dq2), c21 = h * dq1, c22 = 0.0;
    const double g12 = z[4] * r[VR_G] * cos(q1 + q2);
    const double g1 = z[3] * r[VR_G] * cos(q1) + g12, g2 = g12;
    double t1 = m11 * a1 + m12 * a2 + c11 * v1 + c12 * v2 + g1;
    double t2 = m12 * a1 + m22 * a2 + c21 * v1 + c22 * v2 + g2;
    t1 -= r[VR_K1_1] * s1 + r[VR_K2_1] * sig(s1, r[VR_SIGMA]);
    t2 -= r[VR_K1_2] * s2 + r[VR_K2_2] * sig(s2, r[VR_SIGMA]);
    /* RbfNetwork: every centre is the same in all four dimensions */
    const double x[4] = {q1, q2, dq1, dq2};
    double sum1 = 0.0, sum2 = 0.0;
    for (int i = 0; i < 4; i++) sum1 += x[i];
    for (int i = 0; i < 4; i++) sum2 += x[i] * x[i];
    const double k = 1.0 / (2.0 * r[VR_RBF_B] * r[VR_RBF_B]);
    for (int j = 0; j < s->nodes; j++) {
        double c = r[VR_RBF_C0] + (double)j * r[VR_RBF_DC];
        s->phi[j] = exp(-(sum2 - 2.0 * c * sum1 + 4.0 * c * c) * k);
    }
    for (int j = 0; j < s->nodes; j++) {
        t1 -= s->W[j][0] * s->phi[j];
        t2 -= s->W[j][1] * s->phi[j];
    }
    double den = norm2(s1, s2) + r[VR_DELTA];
    if (den > r[VR_S_EPS]) {
        double gain = (s->omega + r[VR_ETA]) / den;
        t1 -= gain * s1;
        t2 -= gain * s2;
    }
    s->e[0] = e1; s->e[1] = e2;
    s->s[0] = s1; s->s[1] = s2;
    r[VR_TAU1] = t1; r[VR_TAU2] = t2;
    r[VR_E1] = e1; r[VR_E2] = e2;
    r[VR_S1] = s1; r[VR_S2] = s2;
    double w = 0.0;
    for (int j = 0; j < s->nodes; j++) w += s->W[j][0] * s->W[j][0] + s->W[j][1] * s->W[j][1];
    r[VR_W_NORM] = sqrt(w);
    r[VR_OMEGA_HAT] = s->omega;
}

/* NtsmState.advance and Estimates.advance: explicit Euler over h with the sample held */
static void advance(State *s, double h)
{
    const double *r = s->r;
    s->integral[0] = s->integral[0] + h * sig(s->e[0], r[VR_R2]);
    s->integral[1] = s->integral[1] + h * sig(s->e[1], r[VR_R2]);
    double gh = r[VR_GAMMA] * h;
    for (int j = 0; j < s->nodes; j++) {
        s->W[j][0] += gh * s->phi[j] * s->s[0];
        s->W[j][1] += gh * s->phi[j] * s->s[1];
    }
    double ns = norm2(s->s[0], s->s[1]);
    if (ns >= r[VR_MU]) s->omega += h * r[VR_XI] * ns;
}

static void defaults(State *s)
{
    static const double start[N_VR] = {
        [VR_K1_1] = 11.8, [VR_K1_2] = 11.2, [VR_K2_1] = 8.0, [VR_K2_2] = 7.8, [VR_SIGMA] = 0.12,
        [VR_GAMMA] = 17.8, [VR_XI] = 1.1, [VR_MU] = 0.05, [VR_ETA] = 0.5, [VR_DELTA] = 0.0, [VR_S_EPS] = 1e-9,
        [VR_Z1] = 2.5, [VR_Z2] = 0.7, [VR_Z3] = 0.8, [VR_Z4] = 3.0, [VR_Z5] = 0.8, [VR_G] = 9.8,
        [VR_RBF_C0] = -1.5, [VR_RBF_DC] = 0.5, [VR_RBF_B] = 10.0, [VR_DDQR_FILTER] = 0.01,
        [VR_LAM1] = 6.6, [VR_LAM2] = 6.1, [VR_ALPHA1] = 11.5, [VR_ALPHA2] = 11.8, [VR_BETA1] = 5.15,
        [VR_BETA2] = 3.15, [VR_R1] = 1.2, [VR_R2] = 0.48};
    memset(s, 0, sizeof *s);
    memcpy(s->r, start, sizeof start);
    s->r[VR_NEXT_EVENT] = INFINITY;
    s->nodes = 7;
    s->source = SOURCE_INPUT;
}

/* The checks of the pythonfmu NtsmController, in its order, with its words. */
static int parameters_in_range(Controller *c)
{
    const Host *h = &c->host;
    const double *r = c->s.r;
    if (c->s.source < SOURCE_INPUT || c->s.source > SOURCE_ZERO)
        return refuse_option(h, "ddqr_source", "0 input; 1 low_pass; 2 from_velocity; 3 zero", c->s.source);
    int filtered = c->s.source == SOURCE_LOW_PASS || c->s.source == SOURCE_FROM_VELOCITY;
    if (filtered && !(r[VR_DDQR_FILTER] > 0.0)) return refuse(h, "ddqr_filter", "positive", r[VR_DDQR_FILTER]);
    if (!(0.0 < r[VR_SIGMA] && r[VR_SIGMA] <= 1.0))
        return refuse(h, "sigma", "in (0, 1]: 1 is the linear, not finite-time, reaching law", r[VR_SIGMA]);
    static const int nonnegative[] = {VR_GAMMA, VR_XI, VR_MU, VR_ETA, VR_DELTA, VR_S_EPS, VR_K1_1, VR_K1_2,
                                      VR_K2_1, VR_K2_2};
    for (size_t i = 0; i < sizeof nonnegative / sizeof *nonnegative; i++)
        if (!(r[nonnegative[i]] >= 0.0)) return refuse(h, NAMES[nonnegative[i]], "0 or more", r[nonnegative[i]]);
    if (c->s.nodes < 1) return refuse(h, "rbf_nodes", "1 or more", c->s.nodes);
    if (c->s.nodes > RBF_MAX) return refuse(h, "rbf_nodes", "at most 64 in the C twin", c->s.nodes);
    if (!(r[VR_RBF_B] > 0.0)) return refuse(h, "rbf_b", "positive", r[VR_RBF_B]);
    static const int surface[] = {VR_LAM1, VR_LAM2, VR_ALPHA1, VR_ALPHA2, VR_BETA1, VR_BETA2};
    for (size_t i = 0; i < sizeof surface / sizeof *surface; i++)
        if (!(r[surface[i]] >= 0.0)) return refuse(h, NAMES[surface[i]], "0 or more", r[surface[i]]);
    if (!(1.0 < r[VR_R1] && r[VR_R1] < 2.0)) return refuse(h, "r1", "in (1, 2)", r[VR_R1]);
    if (!(0.0 < r[VR_R2] && r[VR_R2] < 1.0)) return refuse(h, "r2", "in (0, 1)", r[VR_R2]);
    if (!(r[VR_SAMPLE_PERIOD] >= 0.0)) return refuse(h, "sample_period", "0 or more", r[VR_SAMPLE_PERIOD]);
    return 1;
}

/* SlidingModeFace.initialize: the outputs at the start time, every state reset */
static int initialize(Controller *c)
{
    State *s = &c->s;
    if (!parameters_in_range(c)) return 0;
    memset(s->filters, 0, sizeof s->filters);
    s->since_sample = 0.0;
    filter_accel(s, 0.0);
    memset(s->W, 0, sizeof s->W);
    s->omega = 0.0;
    s->integral[0] = s->integral[1] = 0.0;
    s->r[VR_NEXT_EVENT] = sampling_start(&s->sampling, s->r[VR_SAMPLE_PERIOD], s->start_time);
    evaluate(s);
    return 1;
}

FMU_COMMON_FUNCTIONS
FMU_NO_STRINGS
FMU_NONE_OF(Boolean, Controller, NAMES, N_VR)
FMU_STATE_FUNCTIONS(Controller, State, s)

static void on_instantiate(Controller *c) { defaults(&c->s); }

FMU_INSTANCE_FUNCTIONS(Controller, "NtsmControllerC", on_instantiate)

FMU_LIFECYCLE_FUNCTIONS(Controller, initialize, defaults)

static int is_integer(fmi2ValueReference vr) { return vr == VR_RBF_NODES || vr == VR_DDQR_SOURCE; }
static int readable(fmi2ValueReference k) { return k < N_VR && !is_integer(k); }
/* the inputs and the parameters */
static int settable(fmi2ValueReference k)
{
    return k <= VR_DELAY_ACCEL || k == VR_SAMPLE_PERIOD || (k >= VR_K1_1 && k < N_VR && !is_integer(k));
}

FMU_REAL_FUNCTIONS(Controller, initialize, readable, settable, NAMES, N_VR)

static int *integer(State *s, fmi2ValueReference vr)
{
    return vr == VR_RBF_NODES ? &s->nodes : vr == VR_DDQR_SOURCE ? &s->source : NULL;
}

FMU_INTEGER_FUNCTIONS(Controller, integer, NAMES, N_VR)

/* SlidingModeFace.do_step */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    (void)noSetPrior;
    State *s = &((Controller *)c)->s;
    advance(s, h);
    s->since_sample += h;
    if (sampling_due(&s->sampling, t + h, &s->r[VR_NEXT_EVENT])) {
        filter_accel(s, s->since_sample);
        s->since_sample = 0.0;
        evaluate(s);
    }
    return fmi2OK;
}
