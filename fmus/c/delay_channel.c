/*
 * DelayChannelC: the continuous mode of the DelayChannel (teleopmodels/delay.py and
 * fmus/fmu_delay_channel.py) in C, the twin of the pythonfmu DelayChannel (same
 * variables and value references, see delay_channel.xml).
 *
 *   y(t) = u(t - d(t)),  d(t) = d0 + sum_i a_i sin(w_i t)  (delay_kind sum_of_sines; constant: d0)
 *
 * The input is sampled at every communication point (the value held over the step
 * starting there) and the output interpolated linearly between samples; before
 * t - d(t) reaches the first sample the output is y0. `delay`, `delay_rate` and
 * `delay_accel` are d, d' and d''. Packet mode (mode packet) and traces are refused at
 * initialization: they are the pythonfmu DelayChannel's. No direct feedthrough.
 *
 * d0 is tunable: set between steps, it moves from the next step on to its new value at
 * (1 - sum |a_i w_i|) / 2 s/s (teleopmodels.delay.Retune), never jumping.
 */
#include <math.h>

#include "fmu_common.h"

#define WIDTH 6
/* Value references, one numbering over all types as in the pythonfmu FMU. */
enum {
    VR_MODE, VR_KIND, VR_D0, VR_A1, VR_A2, VR_A3, VR_W1, VR_W2, VR_W3, VR_Y01,
    VR_SEND_PERIOD = VR_Y01 + WIDTH, VR_SEED, VR_JITTER_KIND, VR_JITTER_MEAN, VR_JITTER_SCALE, VR_JITTER_SHAPE,
    VR_LOSS_KIND, VR_LOSS_RATE, VR_GE_P, VR_GE_R, VR_GE_LOSS_GOOD, VR_GE_LOSS_BAD, VR_TRACE, VR_RATE_FILTER,
    VR_U1, VR_Y1 = VR_U1 + WIDTH, VR_DELAY = VR_Y1 + WIDTH, VR_DELAY_RATE, VR_DELAY_ACCEL, VR_NEXT,
    VR_SENT, VR_DELIVERED, VR_LOST, VR_STALE, N_VR
};
#define FIRST_TRIM 4096

static const char *const NAMES[N_VR] = {
    "mode", "delay_kind", "d0", "a[1]", "a[2]", "a[3]", "w[1]", "w[2]", "w[3]",
    "y0[1]", "y0[2]", "y0[3]", "y0[4]", "y0[5]", "y0[6]", "send_period", "seed", "jitter_kind", "jitter_mean",
    "jitter_scale", "jitter_shape", "loss_kind", "loss_rate", "ge_p", "ge_r", "ge_loss_good", "ge_loss_bad",
    "trace", "rate_filter", "u[1]", "u[2]", "u[3]", "u[4]", "u[5]", "u[6]",
    "y[1]", "y[2]", "y[3]", "y[4]", "y[5]", "y[6]", "delay", "delay_rate", "delay_accel", "next_event_time",
    "packets_sent", "packets_delivered", "packets_lost", "packets_stale"};

static int is_integer(fmi2ValueReference vr)
{
    return vr == VR_MODE || vr == VR_KIND || vr == VR_SEED || vr == VR_JITTER_KIND || vr == VR_LOSS_KIND;
}

/* The samples: times (s) and values, oldest first. */
typedef struct {
    double *t;
    double (*v)[WIDTH];
    size_t n, cap, trim_at;
} History;

/* A move of d0 (Retune): from origin at start to target at rate (s/s), over at end. */
typedef struct {
    double start, origin, target, rate, end;
    int on;
} Move;

typedef struct {
    double r[N_VR];      /* every Real by value reference */
    int i[N_VR];         /* every Integer by value reference */
    char trace[512];
    double start_time, horizon;
    double d0, tuned;    /* the constant part in use when no move is on; the d0 last taken */
    Move move;
    int initializing, kind;
    History h;
} State;

typedef struct {
    State s;
    Host host;
} Channel;

static int history_reserve(History *h, size_t n)
{
    if (n <= h->cap) return 1;
    size_t cap = h->cap ? 2 * h->cap : 1024;
    while (cap < n) cap *= 2;
    double *t = realloc(h->t, cap * sizeof *t);
    if (!t) return 0;
    h->t = t;
    double (*v)[WIDTH] = realloc(h->v, cap * sizeof *v);
    if (!v) return 0;
    h->v = v;
    h->cap = cap;
    return 1;
}

/* The first index whose time is > t (bisect_right). */
static size_t after(const History *h, double t)
{
    size_t lo = 0, hi = h->n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (t < h->t[mid]) hi = mid; else lo = mid + 1;
    }
    return lo;
}

/* SampleHistory.forget_before: drop what no query at or after t needs (keep one before t). */
static void forget_before(History *h, double t)
{
    size_t i = after(h, t);
    if (i < 2) return;
    i -= 1;
    memmove(h->t, h->t + i, (h->n - i) * sizeof *h->t);
    memmove(h->v, h->v + i, (h->n - i) * sizeof *h->v);
    h->n -= i;
}

/* SampleHistory.append, then the amortised trim of the Python channel's _sample. */
static int sample(State *s, double t)
{
    History *h = &s->h;
    if (h->n && t <= h->t[h->n - 1]) {
        if (t < h->t[h->n - 1]) return 0;  /* older than the newest: out of order */
        memcpy(h->v[h->n - 1], &s->r[VR_U1], sizeof h->v[0]);
        return 1;
    }
    if (!history_reserve(h, h->n + 1)) return 0;
    h->t[h->n] = t;
    memcpy(h->v[h->n], &s->r[VR_U1], sizeof h->v[0]);
    h->n += 1;
    if (h->n > h->trim_at) {
        forget_before(h, t - s->horizon);
        h->trim_at = 2 * h->n > FIRST_TRIM ? 2 * h->n : FIRST_TRIM;
    }
    return 1;
}

/* DelayModel.derivatives: (d, d', d'') at t, with constant part d0. */
static void derivatives(const State *s, double t, double d0, double out[3])
{
    const double *r = s->r;
    double d = d0, dd = 0.0, ddd = 0.0;
    if (s->kind == 1) {
        for (int k = 0; k < 3; k++) {
            double ai = r[VR_A1 + k], wi = r[VR_W1 + k];
            double sn = sin(wi * t), cs = cos(wi * t);
            d += ai * sn;
            dd += ai * wi * cs;
            ddd -= ai * wi * wi * sn;
        }
    }
    out[0] = d; out[1] = dd; out[2] = ddd;
}

/* The Python channel's _publish at t: y = the history at t - d(t), else y0. */
static void publish(State *s, double t)
{
    double d[3];
    Move *m = &s->move;
    if (m->on && t >= m->end) { s->d0 = m->target; m->on = 0; }
    if (!m->on) derivatives(s, t, s->d0, d);
    else {
        derivatives(s, t, m->origin + m->rate * (t - m->start), d);
        d[1] += m->rate;
    }
    const History *h = &s->h;
    double q = t - d[0], *y = &s->r[VR_Y1];
    size_t i = after(h, q);
    if (i == 0) memcpy(y, &s->r[VR_Y01], WIDTH * sizeof *y);
    else if (i == h->n) memcpy(y, h->v[h->n - 1], WIDTH * sizeof *y);
    else {
        double t0 = h->t[i - 1], w = (q - t0) / (h->t[i] - t0);
        for (int k = 0; k < WIDTH; k++) {
            double a = h->v[i - 1][k], b = h->v[i][k];
            y[k] = a + w * (b - a);
        }
    }
    s->r[VR_DELAY] = d[0]; s->r[VR_DELAY_RATE] = d[1]; s->r[VR_DELAY_ACCEL] = d[2];
}

/* The Python channel's initialize, continuous mode: checks, a new history, the first sample. */
static int initialize(Channel *c)
{
    State *s = &c->s;
    const double *r = s->r;
    s->kind = s->i[VR_KIND];
    if (s->kind < 0 || s->kind > 2) return refuse_option(&c->host, "delay_kind", "0 constant; 1 sum_of_sines; 2 trace", s->kind);
    if (s->i[VR_MODE] == 1) {
        say(&c->host, fmi2Error, "mode packet is not in DelayChannelC: use the pythonfmu DelayChannel");
        return 0;
    }
    if (s->i[VR_MODE] != 0) return refuse_option(&c->host, "mode", "0 continuous; 1 packet", s->i[VR_MODE]);
    if (s->kind == 2) {
        say(&c->host, fmi2Error, "delay_kind trace needs mode packet");
        return 0;
    }
    if (!(0.0 <= r[VR_D0] && r[VR_D0] < 1e6)) return refuse(&c->host, "d0", "a delay in s, 0 or more", r[VR_D0]);
    double amplitude = 0.0, slope = 0.0;
    for (int k = 0; k < 3; k++) {
        amplitude += fabs(r[VR_A1 + k]);
        slope += fabs(r[VR_A1 + k] * r[VR_W1 + k]);
    }
    if (s->kind == 1 && !(r[VR_D0] - amplitude >= 0.0))
        return refuse(&c->host, "d0", "at least sum |a[i]|, so that the delay is never negative", r[VR_D0]);
    if (s->kind == 1 && !(slope < 1.0))
        return refuse(&c->host, "a[1]", "such that sum |a[i] w[i]| < 1 (|d'| < 1: the signal is never received "
                                        "backwards)", r[VR_A1]);
    s->horizon = s->kind == 1 ? r[VR_D0] + amplitude : r[VR_D0];
    s->d0 = s->tuned = r[VR_D0];
    s->move.on = 0;
    s->h.n = 0;
    s->h.trim_at = FIRST_TRIM;
    if (!sample(s, s->start_time)) return 0;
    publish(s, s->start_time);
    return 1;
}

/* DelayModel.amplitude and retune_rate. */
static double amplitude(const State *s)
{
    double sum = 0.0;
    if (s->kind == 1) for (int k = 0; k < 3; k++) sum += fabs(s->r[VR_A1 + k]);
    return sum;
}

static double retune_rate(const State *s)
{
    double slope = 0.0;
    if (s->kind == 1) for (int k = 0; k < 3; k++) slope += fabs(s->r[VR_A1 + k] * s->r[VR_W1 + k]);
    return (1.0 - slope) / 2.0;
}

/* The Python channel's _retuned at t: check the new d0, move there from where d0 is now. */
static int retune(Channel *c, double t)
{
    State *s = &c->s;
    double d0 = s->r[VR_D0];
    Move *m = &s->move;
    if (!(0.0 <= d0 && d0 < 1e6)) return refuse(&c->host, "d0", "a delay in s, 0 or more", d0);
    if (s->kind == 1 && !(d0 - amplitude(s) >= 0.0))
        return refuse(&c->host, "d0", "at least sum |a[i]|, so that the delay is never negative", d0);
    double now = !m->on ? s->d0 : t >= m->end ? m->target : m->origin + m->rate * (t - m->start);
    s->d0 = now;
    m->on = now != d0;
    if (m->on) {
        m->start = t; m->origin = now; m->target = d0;
        m->rate = copysign(retune_rate(s), d0 - now);
        m->end = t + (d0 - now) / m->rate;
    }
    double bound = d0 + amplitude(s);
    if (bound > s->horizon) s->horizon = bound;
    s->tuned = d0;
    return 1;
}

static void defaults(State *s)
{
    static const double a[3] = {0.05, 0.06, 0.02}, w[3] = {1.0, 3.0, 6.0};
    s->i[VR_KIND] = 1; s->i[VR_SEED] = 1;
    s->r[VR_D0] = 0.2;
    for (int k = 0; k < 3; k++) { s->r[VR_A1 + k] = a[k]; s->r[VR_W1 + k] = w[k]; }
    s->r[VR_SEND_PERIOD] = 0.001; s->r[VR_JITTER_SHAPE] = 1.0; s->r[VR_GE_R] = 1.0; s->r[VR_GE_LOSS_BAD] = 1.0;
    s->r[VR_RATE_FILTER] = 0.1; s->r[VR_NEXT] = INFINITY;
}

static void on_instantiate(Channel *c) { defaults(&c->s); }

FMU_COMMON_FUNCTIONS
FMU_NONE_OF(Boolean, Channel, NAMES, N_VR)
FMU_INSTANCE_FUNCTIONS(Channel, "DelayChannelC", on_instantiate)

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop)
{
    (void)tolDef; (void)tol; (void)stopDef; (void)stop;
    ((Channel *)c)->s.start_time = start;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ((Channel *)c)->s.initializing = 1;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Channel *ch = c;
    if (!initialize(ch)) return fmi2Error;
    ch->s.initializing = 0;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }
fmi2Status fmi2Reset(fmi2Component c) { (void)c; return fmi2Error; }

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Channel *ch = c;
    if (ch->s.initializing && !initialize(ch)) return fmi2Error; /* the outputs follow what is set so far */
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_VR || is_integer(vr[k]) || vr[k] == VR_TRACE)
            return refuse_access(&ch->host, "fmi2GetReal", vr[k], NAMES, N_VR);
        v[k] = ch->s.r[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Channel *ch = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= VR_Y1 || is_integer(vr[k]) || vr[k] == VR_TRACE)
            return refuse_access(&ch->host, "fmi2SetReal", vr[k], NAMES, N_VR);
        ch->s.r[vr[k]] = v[k];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    Channel *ch = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_VR || !is_integer(vr[k])) return refuse_access(&ch->host, "fmi2GetInteger", vr[k], NAMES, N_VR);
        v[k] = ch->s.i[vr[k]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    Channel *ch = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] >= N_VR || !is_integer(vr[k])) return refuse_access(&ch->host, "fmi2SetInteger", vr[k], NAMES, N_VR);
        ch->s.i[vr[k]] = v[k];
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{
    Channel *ch = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != VR_TRACE) return refuse_access(&ch->host, "fmi2GetString", vr[k], NAMES, N_VR);
        v[k] = ch->s.trace;
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{
    Channel *ch = c;
    for (size_t k = 0; k < n; k++) {
        if (vr[k] != VR_TRACE) return refuse_access(&ch->host, "fmi2SetString", vr[k], NAMES, N_VR);
        snprintf(ch->s.trace, sizeof ch->s.trace, "%s", v[k] ? v[k] : "");
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    Channel *ch = c;
    (void)noSetPrior;
    if (ch->s.r[VR_D0] != ch->s.tuned && !retune(ch, t)) return fmi2Error;
    if (!sample(&ch->s, t)) {
        say(&ch->host, fmi2Error, "a step that starts before the newest sample, or no memory for one more");
        return fmi2Error;
    }
    publish(&ch->s, t + h);
    return fmi2OK;
}

/* FMU state: the State struct and a copy of its history (a struct copy would share it). */
static State *state_copy(const State *from)
{
    State *to = malloc(sizeof *to);
    if (!to) return NULL;
    *to = *from;
    to->h.t = NULL; to->h.v = NULL; to->h.cap = 0;
    if (!history_reserve(&to->h, from->h.n ? from->h.n : 1)) { free(to->h.t); free(to->h.v); free(to); return NULL; }
    memcpy(to->h.t, from->h.t, from->h.n * sizeof *from->h.t);
    memcpy(to->h.v, from->h.v, from->h.n * sizeof *from->h.v);
    return to;
}

static void state_free(State *s)
{
    if (!s) return;
    free(s->h.t); free(s->h.v); free(s);
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *st)
{
    State *copy = state_copy(&((Channel *)c)->s);
    if (!copy) return fmi2Error;
    state_free(*st);
    *st = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate st)
{
    Channel *ch = c;
    if (!st) return fmi2Error;
    State *copy = state_copy(st);
    if (!copy) return fmi2Error;
    free(ch->s.h.t); free(ch->s.h.v);
    ch->s = *copy;
    free(copy);
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *st)
{
    (void)c;
    state_free(*st);
    *st = NULL;
    return fmi2OK;
}

/* Serialized: the State struct (its history pointers meaningless), then the samples. */
static size_t serialized_size(const State *s)
{
    return sizeof *s + s->h.n * (sizeof *s->h.t + sizeof *s->h.v);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate st, size_t *size)
{
    (void)c;
    *size = serialized_size(st);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate st, fmi2Byte bytes[], size_t size)
{
    const State *s = st;
    (void)c;
    if (size < serialized_size(s)) return fmi2Error;
    memcpy(bytes, s, sizeof *s);
    memcpy(bytes + sizeof *s, s->h.t, s->h.n * sizeof *s->h.t);
    memcpy(bytes + sizeof *s + s->h.n * sizeof *s->h.t, s->h.v, s->h.n * sizeof *s->h.v);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *st)
{
    (void)c;
    if (size < sizeof(State)) return fmi2Error;
    State head;
    memcpy(&head, bytes, sizeof head);
    if (size != sizeof head + head.h.n * (sizeof *head.h.t + sizeof *head.h.v)) return fmi2Error;
    head.h.t = (double *)(bytes + sizeof head);  /* read in place, then copied */
    head.h.v = (double (*)[WIDTH])(bytes + sizeof head + head.h.n * sizeof *head.h.t);
    State *copy = state_copy(&head);
    if (!copy) return fmi2Error;
    *st = copy;
    return fmi2OK;
}
