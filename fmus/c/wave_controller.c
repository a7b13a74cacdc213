/*
 * WaveControllerC: one end of a wave-variable teleoperator (teleopmodels/wave.py, with
 * the sampling of teleopmodels/controller_fmi.py) in C, the twin of the pythonfmu
 * WaveController (same variables and value references, see wave_controller.xml): every
 * treatment of the received wave (none, the varying-delay gain, the time-domain
 * passivity observer and controller). Every expression is evaluated in the Python
 * model's order, so the two agree to the bit.
 */
#include <math.h>

#include "fmu_common.h"
#include "sampling.h"


/* Value references: Reals, except the Enumerations side (23) and treatment (24). */
enum {
    VR_Q1, VR_Q2, VR_DQ1, VR_DQ2, VR_QR1, VR_QR2, VR_DQR1, VR_DQR2, VR_DDQR1, VR_DDQR2,
    VR_DELAY, VR_DELAY_RATE, VR_DELAY_ACCEL,
    VR_TAU1, VR_TAU2, VR_E1, VR_E2, VR_S1, VR_S2, VR_W_NORM, VR_OMEGA_HAT,
    VR_SAMPLE_PERIOD, VR_NEXT_EVENT, VR_SIDE, VR_TREATMENT,
    VR_B1, VR_B2, VR_KP1, VR_KP2, VR_KV1, VR_KV2, VR_Z1, VR_Z2, VR_Z3, VR_Z4, VR_Z5, VR_G,
    VR_W_IN1, VR_W_IN2, VR_E_IN, VR_W_OUT1, VR_W_OUT2, VR_E_SENT, VR_E_PORT, VR_E_OBS, VR_E_PC,
    N_VR
};

enum { SIDE_MASTER, SIDE_SLAVE };
enum { TREATMENT_NONE, TREATMENT_DELAY_GAIN, TREATMENT_TDPA };

static const char *const NAMES[N_VR] = {
    "q[1]", "q[2]", "dq[1]", "dq[2]", "qr[1]", "qr[2]", "dqr[1]", "dqr[2]", "ddqr[1]", "ddqr[2]",
    "delay", "delay_rate", "delay_accel",
    "tau[1]", "tau[2]", "e[1]", "e[2]", "s[1]", "s[2]", "W_norm", "omega_hat",
    "sample_period", "next_event_time", "side", "treatment",
    "b[1]", "b[2]", "Kp[1]", "Kp[2]", "Kv[1]", "Kv[2]", "z_nom[1]", "z_nom[2]", "z_nom[3]", "z_nom[4]", "z_nom[5]", "g",
    "w_in[1]", "w_in[2]", "E_in", "w_out[1]", "w_out[2]", "E_sent", "E_port", "E_obs", "E_pc"};

typedef struct {
    double r[N_VR];
    int side, treatment, initializing;
    double start_time;
    /* the commanded position and velocity (slave side), the power into the channel held
       over the step, the time since the last sample; the limiter's energies out and
       dissipated (teleopmodels.wave.EnergyLimiter) */
    double qd[2], dqd[2], power, since_sample, out, dissipated;
    Sampling sampling;
} State;

typedef struct {
    State s;
    Host host;
} Controller;

/* EnergyLimiter.limit: the wave w to let out over h s, given E_in; scales w in place */
static void limit(State *s, double w[2], double energy_in, double h)
{
    double wanted = 0.5 * h * (w[0] * w[0] + w[1] * w[1]);
    double available = energy_in - s->out, scale;
    if (available <= 0.0) scale = 0.0;
    else if (wanted > available) scale = sqrt(available / wanted);
    else scale = 1.0;
    w[0] = w[0] * scale;
    w[1] = w[1] * scale;
    s->out += wanted * scale * scale;
    s->dissipated += wanted * (1.0 - scale * scale);
}

/* WaveController._evaluate: the received wave treated, the port's law, the outputs */
static void evaluate(State *s)
{
    double *r = s->r;
    const double h = s->since_sample;
    double w[2] = {r[VR_W_IN1], r[VR_W_IN2]};
    if (s->treatment == TREATMENT_DELAY_GAIN) {
        double k = r[VR_DELAY_RATE] < 1.0 ? sqrt(1.0 - r[VR_DELAY_RATE]) : 0.0; /* delay_gain */
        w[0] = k * w[0];
        w[1] = k * w[1];
    }
    if (s->treatment == TREATMENT_TDPA) limit(s, w, r[VR_E_IN], h);
    else s->out += 0.5 * h * (w[0] * w[0] + w[1] * w[1]); /* EnergyLimiter.book */
    const double q[2] = {r[VR_Q1], r[VR_Q2]}, dq[2] = {r[VR_DQ1], r[VR_DQ2]};
    /* teleopmodels.arm.gravity of the nominal model */
    const double g12 = r[VR_Z5] * r[VR_G] * cos(q[0] + q[1]);
    const double g0[2] = {r[VR_Z4] * r[VR_G] * cos(q[0]) + g12, g12};
    double u[2];
    for (int j = 0; j < 2; j++) {
        const double b = r[VR_B1 + j];
        if (s->side == SIDE_MASTER) { /* master_port */
            double f = b * dq[j] - sqrt(2.0 * b) * w[j];
            u[j] = sqrt(2.0 * b) * dq[j] - w[j];
            r[VR_TAU1 + j] = g0[j] - f;
        } else { /* slave_port */
            const double kp = r[VR_KP1 + j], kv = r[VR_KV1 + j];
            double f = b * (kp * (s->qd[j] - q[j]) + kv * (sqrt(2.0 / b) * w[j] - dq[j])) / (b + kv);
            s->dqd[j] = (sqrt(2.0 * b) * w[j] - f) / b;
            u[j] = w[j] - sqrt(2.0 / b) * f;
            r[VR_TAU1 + j] = g0[j] + f;
        }
    }
    r[VR_W_OUT1] = u[0];
    r[VR_W_OUT2] = u[1];
    r[VR_E_SENT] += 0.5 * h * (u[0] * u[0] + u[1] * u[1]);
    s->power = 0.5 * (u[0] * u[0] + u[1] * u[1] - w[0] * w[0] - w[1] * w[1]); /* wave_power */
    r[VR_E1] = q[0] - r[VR_QR1];
    r[VR_E2] = q[1] - r[VR_QR2];
    r[VR_E_OBS] = r[VR_E_IN] - s->out;
    r[VR_E_PC] = s->dissipated;
}

static void defaults(State *s)
{
    static const double start[N_VR] = {
        [VR_B1] = 25.0, [VR_B2] = 25.0, [VR_KP1] = 300.0, [VR_KP2] = 300.0, [VR_KV1] = 30.0, [VR_KV2] = 30.0,
        [VR_Z1] = 2.5, [VR_Z2] = 0.7, [VR_Z3] = 0.8, [VR_Z4] = 3.0, [VR_Z5] = 0.8, [VR_G] = 9.8};
    memset(s, 0, sizeof *s);
    memcpy(s->r, start, sizeof start);
    s->r[VR_NEXT_EVENT] = INFINITY;
}

/* The checks of the pythonfmu WaveController, in its order, with its words. */
static int parameters_in_range(Controller *c)
{
    const Host *h = &c->host;
    const double *r = c->s.r;
    if (c->s.side < SIDE_MASTER || c->s.side > SIDE_SLAVE)
        return refuse_option(h, "side", "0 master; 1 slave", c->s.side);
    if (c->s.treatment < TREATMENT_NONE || c->s.treatment > TREATMENT_TDPA)
        return refuse_option(h, "treatment", "0 none; 1 delay_gain; 2 tdpa", c->s.treatment);
    for (int k = VR_KP1; k <= VR_KV2; k++)
        if (!(r[k] >= 0.0)) return refuse(h, NAMES[k], "0 or more", r[k]);
    for (int k = VR_B1; k <= VR_B2; k++)
        if (!(r[k] > 0.0)) return refuse(h, NAMES[k], "positive", r[k]);
    if (!(r[VR_SAMPLE_PERIOD] >= 0.0)) return refuse(h, "sample_period", "0 or more", r[VR_SAMPLE_PERIOD]);
    return 1;
}

/* WaveController.initialize: the outputs at the start time, every state reset */
static int initialize(Controller *c)
{
    State *s = &c->s;
    if (!parameters_in_range(c)) return 0;
    s->qd[0] = s->r[VR_Q1]; /* the commanded position starts where the slave is */
    s->qd[1] = s->r[VR_Q2];
    s->dqd[0] = s->dqd[1] = 0.0;
    s->out = s->dissipated = 0.0;
    s->r[VR_E_SENT] = s->r[VR_E_PORT] = s->power = 0.0;
    s->since_sample = 0.0;
    s->r[VR_NEXT_EVENT] = sampling_start(&s->sampling, s->r[VR_SAMPLE_PERIOD], s->start_time);
    evaluate(s);
    return 1;
}

FMU_COMMON_FUNCTIONS
FMU_NO_STRINGS
FMU_NONE_OF(Boolean, Controller, NAMES, N_VR)
FMU_STATE_FUNCTIONS(Controller, State, s)

static void on_instantiate(Controller *c) { defaults(&c->s); }

FMU_INSTANCE_FUNCTIONS(Controller, "WaveControllerC", on_instantiate)

FMU_LIFECYCLE_FUNCTIONS(Controller, initialize, defaults)

static int is_integer(fmi2ValueReference vr) { return vr == VR_SIDE || vr == VR_TREATMENT; }
static int readable(fmi2ValueReference k) { return k < N_VR && !is_integer(k); }
/* the inputs and the parameters */
static int settable(fmi2ValueReference k)
{
    return k <= VR_DELAY_ACCEL || k == VR_SAMPLE_PERIOD || (k >= VR_B1 && k <= VR_E_IN);
}

FMU_REAL_FUNCTIONS(Controller, initialize, readable, settable, NAMES, N_VR)

static int *integer(State *s, fmi2ValueReference vr)
{
    return vr == VR_SIDE ? &s->side : vr == VR_TREATMENT ? &s->treatment : NULL;
}

FMU_INTEGER_FUNCTIONS(Controller, integer, NAMES, N_VR)

/* WaveController.do_step: the channel's energy over the step with the outputs held,
   the commanded position integrated, the law sampled at the step's end if due */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    (void)noSetPrior;
    State *s = &((Controller *)c)->s;
    s->r[VR_E_PORT] += h * s->power;
    s->qd[0] = s->qd[0] + h * s->dqd[0];
    s->qd[1] = s->qd[1] + h * s->dqd[1];
    s->since_sample += h;
    if (sampling_due(&s->sampling, t + h, &s->r[VR_NEXT_EVENT])) {
        evaluate(s);
        s->since_sample = 0.0;
    }
    return fmi2OK;
}
