/*
 * DelayChannelC: the DelayChannel (teleopmodels/delay.py, teleopmodels/network.py and
 * fmus/fmu_delay_channel.py) in C, the twin of the pythonfmu DelayChannel (same
 * variables and value references, see delay_channel.xml), both modes.
 *
 * Continuous mode: y(t) = u(t - d(t)), d(t) = d0 + sum_i a_i sin(w_i t) (delay_kind
 * sum_of_sines; constant: d0). The input is sampled at every communication point (the
 * value held over the step starting there) and the output interpolated linearly
 * between samples; before t - d(t) reaches the first sample the output is y0. `delay`,
 * `delay_rate` and `delay_accel` are d, d' and d''. d0 is tunable: set between steps,
 * it moves from the next step on to its new value at (1 - sum |a_i w_i|) / 2 s/s
 * (teleopmodels.delay.Retune), never jumping.
 *
 * Packet mode: the input is sent every send_period; each packet gets its delay (the
 * profile read at the receive time, or a replayed trace, plus jitter) or is lost; the
 * output is the newest packet delivered, held; `delay` is its age, `delay_rate` and
 * `delay_accel` the estimates from the packets' timestamps; `next_event_time` the next
 * send or delivery. The random stream is CPython's random.Random(seed), drawn in the
 * same order (py_random.h), so the packets are those of the pythonfmu channel to the
 * bit. Bundled traces are in the FMU's resources/traces. d0, jitter_mean, jitter_scale
 * and loss_rate are tunable: the packets sent from the next step on get them.
 *
 * No direct feedthrough in either mode. Time in packet mode is kept in integer
 * nanoseconds, as the master keeps it.
 */
#include <dirent.h>
#include <stdint.h>
#include <sys/stat.h>
#include <math.h>

#define FMU_RELEASE(instance) release(instance)
#include "fmu_common.h"
#include "py_random.h"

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

/* A packet in flight: delivered at `deliver` (ns), sent at `send` (ns), its values. */
typedef struct {
    int64_t deliver, send;
    double v[WIDTH];
} Packet;

/* The packets in flight: a binary heap, first the one delivered first (then sent first,
   the order of the Python channel's heap of (deliver, send, value) tuples). */
typedef struct {
    Packet *p;
    size_t n, cap;
} Flight;

/* teleopmodels.filters.FirstOrder: y (none until the first sample) and its rate. */
typedef struct {
    double y, rate;
    int has_y;
} FirstOrder;

/* One direction of the packet network (teleopmodels.network.PacketLink), with the
   parameters it took at initialization (the tunable ones again when they change). */
typedef struct {
    PyRandom rng;
    Flight flight;
    int64_t period, next_send, held_send, sent, delivered, lost, stale, last_ns;
    double held[WIDTH];
    int has_held, bad, jitter_kind, loss_kind;
    double mean, scale, shape, rate, ge_p, ge_r, loss_good, loss_bad, filter;
    FirstOrder delay, slope;
} Link;

#define TRACE_CHARS 4096

/* A replayed trace, read at initialization: per row its send time and delay (ns; a
   negative delay: lost), and the `trace` parameter it was read for. Not in the FMU
   state: it never changes after initialization. */
typedef struct {
    int64_t *send, *delay;
    size_t n;
    char name[TRACE_CHARS];
} Trace;

#define PATH_CHARS (2 * TRACE_CHARS + 32)
/* Teleopmodels.network.MOST_PACKETS and MOST_TRACE_BYTES. */
#define MOST_PACKETS 10000000
#define MOST_TRACE_BYTES (512L << 20)
/* A computed delay beyond this many ns (146 years) is kept at it: it never arrives. */
#define NEVER_NS ((int64_t)1 << 62)

typedef struct {
    double r[N_VR];      /* every Real by value reference */
    int i[N_VR];         /* every Integer by value reference */
    char trace[TRACE_CHARS];
    double start_time, horizon;
    double d0;           /* the constant part in use (continuous: when no move is on) */
    double tuned[4];     /* d0, jitter_mean, jitter_scale, loss_rate as last taken */
    Move move;
    int initializing, kind, packet;
    History h;
    Link link;
} State;

typedef struct {
    State s;
    Trace trace;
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

/* DelayModel.derivatives: (d, d', d'') at t, with constant part d0 (a trace's profile
   is the constant one). */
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

/* The Python channel's _check_d0. */
static int check_d0(Channel *c, double d0)
{
    if (!(0.0 <= d0 && d0 < 1e6)) return refuse(&c->host, "d0", "a delay in s, 0 or more", d0);
    if (c->s.kind == 1 && !(d0 - amplitude(&c->s) >= 0.0))
        return refuse(&c->host, "d0", "at least sum |a[i]|, so that the delay is never negative", d0);
    return 1;
}

/* The Python channel's _check_packet_parameters (the tunable ones). */
static int check_packet_tunables(Channel *c)
{
    const double *r = c->s.r;
    if (!(r[VR_JITTER_SCALE] >= 0.0)) return refuse(&c->host, "jitter_scale", "0 or more", r[VR_JITTER_SCALE]);
    if (!(0.0 <= r[VR_LOSS_RATE] && r[VR_LOSS_RATE] <= 1.0))
        return refuse(&c->host, "loss_rate", "a probability, in [0, 1]", r[VR_LOSS_RATE]);
    return 1;
}

/* timebase.nearest_tick and to_seconds (ns); a tick beyond NEVER_NS is kept there. */
static int64_t nearest_tick(double seconds)
{
    double ns = nearbyint(seconds * 1e9);  /* round half to even, as Python's round */
    return ns >= (double)NEVER_NS ? NEVER_NS : ns <= -(double)NEVER_NS ? -NEVER_NS : (int64_t)ns;
}

static double to_seconds(int64_t ticks) { return (double)ticks / 1e9; }

/* ---- the packet network (teleopmodels.network) ---- */

static void first_order(FirstOrder *f, double time_constant, double dt, double u)
{
    if (!f->has_y) { f->y = u; f->has_y = 1; return; }
    double g = dt > 0.0 ? -expm1(-dt / time_constant) / dt : 1.0 / time_constant;
    f->rate = g * (u - f->y);
    f->y += f->rate * dt;
}

/* DelayEstimator.update: d' and d'' from a packet's arrival tau and delay d (ns). */
static void estimate(Link *l, int64_t tau, int64_t d)
{
    int first = !l->delay.has_y;
    double dt = to_seconds(tau - l->last_ns);
    l->last_ns = tau;
    first_order(&l->delay, l->filter, dt, to_seconds(d));
    if (!first) first_order(&l->slope, l->filter, dt, l->delay.rate);
}

static int packet_before(const Packet *a, const Packet *b)
{
    return a->deliver < b->deliver || (a->deliver == b->deliver && a->send < b->send);
}

static int flight_push(Flight *f, const Packet *p)
{
    if (f->n == f->cap) {
        size_t cap = f->cap ? 2 * f->cap : 256;
        Packet *grown = realloc(f->p, cap * sizeof *grown);
        if (!grown) return 0;
        f->p = grown;
        f->cap = cap;
    }
    size_t k = f->n++;
    while (k > 0 && packet_before(p, &f->p[(k - 1) / 2])) {
        f->p[k] = f->p[(k - 1) / 2];
        k = (k - 1) / 2;
    }
    f->p[k] = *p;
    return 1;
}

static Packet flight_pop(Flight *f)
{
    Packet first = f->p[0], last = f->p[--f->n];
    size_t k = 0;
    for (;;) {
        size_t child = 2 * k + 1;
        if (child >= f->n) break;
        if (child + 1 < f->n && packet_before(&f->p[child + 1], &f->p[child])) child += 1;
        if (!packet_before(&f->p[child], &last)) break;
        f->p[k] = f->p[child];
        k = child;
    }
    if (f->n) f->p[k] = last;
    return first;
}

/* Loss.lost: whether the next packet is lost (the same number of draws per kind). */
static int lost(Link *l)
{
    if (l->loss_kind == 1) return py_random(&l->rng) < l->rate;
    if (l->loss_kind == 2) {
        double u_state = py_random(&l->rng), u_loss = py_random(&l->rng);
        l->bad = l->bad ? u_state >= l->ge_r : u_state < l->ge_p;
        return u_loss < (l->bad ? l->loss_bad : l->loss_good);
    }
    return 0;
}

/* Jitter.draw into *j (s); 0 where Python raises (a gamma of scale 0). */
static int jitter(Channel *c, double *j)
{
    Link *l = &c->s.link;
    switch (l->jitter_kind) {
    case 1: *j = py_uniform(&l->rng, 0.0, l->scale); return 1;
    case 2:
        if (l->scale <= 0.0) { *j = 0.0 > l->mean ? 0.0 : l->mean; return 1; }
        do *j = py_gauss(&l->rng, l->mean, l->scale); while (!(*j >= 0.0));
        return 1;
    case 3:
        if (py_gammavariate(&l->rng, l->shape, l->scale, j)) return 1;
        say(&c->host, fmi2Error, "gammavariate: alpha and beta must be > 0.0");
        return 0;
    case 4: *j = l->scale * (pow(1.0 - py_random(&l->rng), -1.0 / l->shape) - 1.0); return 1;
    default: *j = 0.0; return 1;
    }
}

/* arrival_for_profile: the tau with tau - d(tau) = send (Newton; |d'| < 1). */
static double arrival(const State *s, double send)
{
    if (s->kind != 1) return send + s->d0;
    double d[3];
    derivatives(s, send, s->d0, d);
    double tau = send + d[0];
    for (int k = 0; k < 50; k++) {
        derivatives(s, tau, s->d0, d);
        double step = (tau - d[0] - send) / (1.0 - d[1]);
        tau -= step;
        if (fabs(step) < 1e-13) break;
    }
    return tau;
}

/* Trace.at: the delay of the last row sent at or before send (the first row before the
   trace starts); negative: lost. */
static int64_t trace_at(const Trace *t, int64_t send)
{
    size_t lo = 0, hi = t->n;
    while (lo < hi) {
        size_t mid = (lo + hi) / 2;
        if (send < t->send[mid]) hi = mid; else lo = mid + 1;
    }
    return t->delay[lo ? lo - 1 : 0];
}

/* PacketLink.send: a packet of the input as it is, sent at `send` (ns); 0 on an error. */
static int send_packet(Channel *c, int64_t send)
{
    State *s = &c->s;
    Link *l = &s->link;
    l->sent += 1;
    int is_lost = lost(l);
    double j;
    if (!jitter(c, &j)) return 0;
    int64_t base;
    if (s->kind == 2) base = trace_at(&c->trace, send);
    else base = nearest_tick(arrival(s, to_seconds(send))) - send;
    if (is_lost || base < 0) {
        l->lost += 1;
        return 1;
    }
    Packet p = {.deliver = send + base + nearest_tick(j), .send = send};
    memcpy(p.v, &s->r[VR_U1], sizeof p.v);
    if (flight_push(&l->flight, &p)) return 1;
    say(&c->host, fmi2Error, "no memory for one more packet in flight");
    return 0;
}

/* PacketLink.deliver_until: every packet due at or before t (ns), in arrival order. */
static void deliver_until(Link *l, int64_t t)
{
    while (l->flight.n && l->flight.p[0].deliver <= t) {
        Packet p = flight_pop(&l->flight);
        if (p.send <= l->held_send) {
            l->stale += 1;
            continue;
        }
        l->delivered += 1;
        l->held_send = p.send;
        memcpy(l->held, p.v, sizeof l->held);
        l->has_held = 1;
        estimate(l, p.deliver, p.deliver - p.send);
    }
}

/* The Python channel's _publish_packets at now (ns). */
static void publish_packets(State *s, int64_t now)
{
    Link *l = &s->link;
    double *r = s->r;
    if (l->has_held) {
        memcpy(&r[VR_Y1], l->held, sizeof l->held);
        r[VR_DELAY] = to_seconds(now - l->held_send);
    } else r[VR_DELAY] = 0.0;
    r[VR_DELAY_RATE] = l->delay.rate;
    r[VR_DELAY_ACCEL] = l->slope.rate;
    r[VR_SENT] = (double)l->sent; r[VR_DELIVERED] = (double)l->delivered;
    r[VR_LOST] = (double)l->lost; r[VR_STALE] = (double)l->stale;
    /* a send due now happens at the start of the next step: the next event is later */
    int64_t next = l->next_send > now ? l->next_send : l->next_send + l->period;
    if (l->flight.n && l->flight.p[0].deliver < next) next = l->flight.p[0].deliver;
    r[VR_NEXT] = to_seconds(next);
}

/* ---- traces (teleopmodels.network.Trace and load_trace) ---- */

static void trace_free(Trace *t)
{
    free(t->send); free(t->delay);
    t->send = t->delay = NULL;
    t->n = 0;
    t->name[0] = '\0';
}

static int is_file(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int trace_error(Channel *c, const char *path, size_t line, const char *what)
{
    char msg[PATH_CHARS + 300];
    if (line) snprintf(msg, sizeof msg, "%s, line %zu: %s", path, line, what);
    else snprintf(msg, sizeof msg, "%s: %s", path, what);
    say(&c->host, fmi2Error, msg);
    return 0;
}

/* A field as Python's float() of its stripped text reads it (decimal or exponent
   notation; a number strtod reads whole), into *x; 0 if it is not one. */
static int number(const char *text, double *x)
{
    char *end;
    if (!*text || strpbrk(text, "xXpP")) return 0;  /* no C hexadecimal floats */
    *x = strtod(text, &end);
    return *end == '\0' && isfinite(*x);
}

static char *stripped(char *text)
{
    while (*text == ' ' || *text == '\t' || *text == '\v' || *text == '\f') text++;
    char *end = text + strlen(text);
    while (end > text && (end[-1] == ' ' || end[-1] == '\t' || end[-1] == '\v' || end[-1] == '\f')) *--end = '\0';
    return text;
}

/* Trace.parse of the text (len bytes, changed in place) of the file `path`. */
static int trace_parse(Channel *c, const char *path, char *text, size_t len)
{
    Trace *t = &c->trace;
    size_t cap = 0, line = 0;
    char *at = text, *stop = text + len;
    while (at < stop) {
        char *eol = at;
        while (eol < stop && *eol != '\n' && *eol != '\r') eol++;
        char *next = eol < stop && *eol == '\r' && eol + 1 < stop && eol[1] == '\n' ? eol + 2 : eol + 1;
        *eol = '\0';
        char *row = stripped(at);
        at = next;
        if (++line == 1 || !*row || *row == '#') continue;  /* the header, blank lines, comments */
        char shown[80], *comma = strchr(row, ',');
        snprintf(shown, sizeof shown, strlen(row) <= 60 ? "%s" : "%.60s...", row);
        if (comma) {
            *comma = '\0';
            char *more = strchr(comma + 1, ',');
            if (more) *more = '\0';  /* further fields are not read */
        }
        char *delay_text = comma ? stripped(comma + 1) : NULL;
        double send_s, delay_s = 0.0;
        int is_lost = !delay_text || !*delay_text || strcmp(delay_text, "lost") == 0;
        if (!number(stripped(row), &send_s) || (!is_lost && !number(delay_text, &delay_s))) {
            char what[200];
            snprintf(what, sizeof what, "expected 'send_time,delay', got '%s'", shown);
            return trace_error(c, path, line, what);
        }
        int64_t send = nearest_tick(send_s), delay = is_lost ? -1 : nearest_tick(delay_s);
        if (!is_lost && delay < 0) return trace_error(c, path, line, "negative delay");
        if (t->n && send <= t->send[t->n - 1]) return trace_error(c, path, line, "send times must increase");
        if (t->n == cap) {
            cap = cap ? 2 * cap : 4096;
            int64_t *s2 = realloc(t->send, cap * sizeof *s2);
            if (s2) t->send = s2;
            int64_t *d2 = s2 ? realloc(t->delay, cap * sizeof *d2) : NULL;
            if (!d2) return trace_error(c, path, 0, "no memory for the trace");
            t->delay = d2;
        }
        t->send[t->n] = send;
        t->delay[t->n] = delay;
        if (++t->n > MOST_PACKETS) return trace_error(c, path, 0, "more than 10000000 packets");
    }
    return t->n ? 1 : trace_error(c, path, 0, "no rows");
}

static int by_name(const void *a, const void *b) { return strcmp(a, b); }

/* The error of load_trace for a name that is no file: the bundled traces listed. */
static int no_trace(Channel *c, const char *bundled, const char *name)
{
    char listed[1024] = "", names[64][256], msg[TRACE_CHARS + 1200];
    size_t n = 0;
    DIR *dir = *bundled ? opendir(bundled) : NULL;
    for (struct dirent *e; dir && n < 64 && (e = readdir(dir));) {
        size_t len = strlen(e->d_name);
        if (len > 4 && len < sizeof names[0] && strcmp(e->d_name + len - 4, ".csv") == 0) strcpy(names[n++], e->d_name);
    }
    if (dir) closedir(dir);
    qsort(names, n, sizeof names[0], by_name);
    for (size_t k = 0; k < n; k++)
        snprintf(listed + strlen(listed), sizeof listed - strlen(listed), "%s%s", k ? ", " : "", names[k]);
    snprintf(msg, sizeof msg, "trace '%s' is neither a bundled trace (%s) nor a file", name, listed);
    say(&c->host, fmi2Error, msg);
    return 0;
}

/* load_trace: the trace named by the parameter, a bundled one (resources/traces) else a
   path; read once (initialization runs again on every fmi2GetReal of its mode). */
static int load_trace(Channel *c)
{
    const char *name = c->s.trace;
    char bundled[TRACE_CHARS + 16], path[PATH_CHARS];
    if (c->trace.n && strcmp(c->trace.name, name) == 0) return 1;
    trace_free(&c->trace);
    if (!*name) {
        say(&c->host, fmi2Error, "delay_kind trace replays a trace: set the parameter 'trace'");
        return 0;
    }
    snprintf(bundled, sizeof bundled, "%s%straces", c->host.resources, *c->host.resources ? "/" : "");
    if (*c->host.resources && *name != '/') snprintf(path, sizeof path, "%s/%s", bundled, name);
    else snprintf(path, sizeof path, "%s", name);
    if (!is_file(path)) snprintf(path, sizeof path, "%s", name);
    if (!is_file(path)) return no_trace(c, *c->host.resources ? bundled : "", name);
    FILE *f = fopen(path, "rb");
    if (!f) return trace_error(c, path, 0, "cannot be read");
    fseek(f, 0, SEEK_END);
    long size = ftell(f);
    if (size > MOST_TRACE_BYTES) {
        fclose(f);
        char what[120];
        snprintf(what, sizeof what, "%ld bytes, more than a trace may have (%ld)", size, MOST_TRACE_BYTES);
        char shown[PATH_CHARS + 8];
        snprintf(shown, sizeof shown, "trace %s", path);
        return trace_error(c, shown, 0, what);
    }
    char *text = size >= 0 ? malloc((size_t)size + 1) : NULL;
    rewind(f);
    size_t got = text ? fread(text, 1, (size_t)size, f) : 0;
    fclose(f);
    if (!text || got != (size_t)size) { free(text); return trace_error(c, path, 0, "cannot be read"); }
    text[got] = '\0';
    int ok = trace_parse(c, path, text, got);
    free(text);
    if (ok) strcpy(c->trace.name, name);
    else trace_free(&c->trace);
    return ok;
}

/* The Python channel's _start_packets: the checks, the link, y0, the first publish. */
static int start_packets(Channel *c)
{
    State *s = &c->s;
    const double *r = s->r;
    Link *l = &s->link;
    int jitter_kind = s->i[VR_JITTER_KIND], loss_kind = s->i[VR_LOSS_KIND];
    if (jitter_kind < 0 || jitter_kind > 4)
        return refuse_option(&c->host, "jitter_kind", "0 none; 1 uniform; 2 normal; 3 gamma; 4 pareto", jitter_kind);
    if (loss_kind < 0 || loss_kind > 2)
        return refuse_option(&c->host, "loss_kind", "0 none; 1 bernoulli; 2 gilbert_elliott", loss_kind);
    if (!(r[VR_SEND_PERIOD] >= 1e-6)) return refuse(&c->host, "send_period", "at least 1e-6 s", r[VR_SEND_PERIOD]);
    if (!check_packet_tunables(c)) return 0;
    if (!(r[VR_JITTER_SHAPE] > 0.0)) return refuse(&c->host, "jitter_shape", "positive", r[VR_JITTER_SHAPE]);
    if (!(r[VR_RATE_FILTER] > 0.0)) return refuse(&c->host, "rate_filter", "positive", r[VR_RATE_FILTER]);
    for (int vr = VR_GE_P; vr <= VR_GE_LOSS_BAD; vr++)
        if (!(0.0 <= r[vr] && r[vr] <= 1.0)) return refuse(&c->host, NAMES[vr], "a probability, in [0, 1]", r[vr]);
    if (s->kind == 2 && !load_trace(c)) return 0;
    Flight flight = l->flight;  /* its memory is used again */
    memset(l, 0, sizeof *l);
    l->flight = flight;
    l->flight.n = 0;
    py_random_seed(&l->rng, s->i[VR_SEED]);
    l->held_send = -1;
    l->jitter_kind = jitter_kind; l->loss_kind = loss_kind;
    l->mean = r[VR_JITTER_MEAN]; l->scale = r[VR_JITTER_SCALE]; l->shape = r[VR_JITTER_SHAPE];
    l->rate = r[VR_LOSS_RATE]; l->ge_p = r[VR_GE_P]; l->ge_r = r[VR_GE_R];
    l->loss_good = r[VR_GE_LOSS_GOOD]; l->loss_bad = r[VR_GE_LOSS_BAD]; l->filter = r[VR_RATE_FILTER];
    l->slope.has_y = 1;  /* the second filter starts at y = 0 */
    l->period = nearest_tick(r[VR_SEND_PERIOD]);
    l->next_send = nearest_tick(s->start_time);
    memcpy(&s->r[VR_Y1], &s->r[VR_Y01], WIDTH * sizeof(double));
    s->packet = 1;
    publish_packets(s, l->next_send);
    return 1;
}

/* The Python channel's initialize: checks, then the first sample or the packet link. */
static int initialize(Channel *c)
{
    State *s = &c->s;
    const double *r = s->r;
    int kind = s->i[VR_KIND], mode = s->i[VR_MODE];
    if (kind < 0 || kind > 2) return refuse_option(&c->host, "delay_kind", "0 constant; 1 sum_of_sines; 2 trace", kind);
    if (mode != 0 && mode != 1) return refuse_option(&c->host, "mode", "0 continuous; 1 packet", mode);
    s->kind = kind;
    if (!check_d0(c, r[VR_D0])) return 0;
    double slope = 0.0;
    for (int k = 0; k < 3; k++) slope += fabs(r[VR_A1 + k] * r[VR_W1 + k]);
    if (kind == 1 && !(slope < 1.0))
        return refuse(&c->host, "a[1]", "such that sum |a[i] w[i]| < 1 (|d'| < 1: the signal is never received "
                                        "backwards)", r[VR_A1]);
    s->d0 = r[VR_D0];
    s->tuned[0] = r[VR_D0]; s->tuned[1] = r[VR_JITTER_MEAN]; s->tuned[2] = r[VR_JITTER_SCALE];
    s->tuned[3] = r[VR_LOSS_RATE];
    s->move.on = 0;
    s->packet = 0;
    if (mode == 1) return start_packets(c);
    if (kind == 2) {
        say(&c->host, fmi2Error, "delay_kind trace needs mode packet");
        return 0;
    }
    s->horizon = r[VR_D0] + amplitude(s);
    s->h.n = 0;
    s->h.trim_at = FIRST_TRIM;
    if (!sample(s, s->start_time)) return 0;
    publish(s, s->start_time);
    return 1;
}

/* The Python channel's _retuned at t: the tunable parameters set since the last step. */
static int retune(Channel *c, double t)
{
    State *s = &c->s;
    double d0 = s->r[VR_D0];
    Move *m = &s->move;
    if (d0 != s->tuned[0]) {
        if (!check_d0(c, d0)) return 0;
        if (s->packet) s->d0 = d0;  /* the packets sent from now on get it */
        else {  /* move there from where d0 is now */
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
        }
    }
    if (s->packet) {
        if (!check_packet_tunables(c)) return 0;
        s->link.mean = s->r[VR_JITTER_MEAN]; s->link.scale = s->r[VR_JITTER_SCALE]; s->link.rate = s->r[VR_LOSS_RATE];
    }
    s->tuned[0] = d0; s->tuned[1] = s->r[VR_JITTER_MEAN]; s->tuned[2] = s->r[VR_JITTER_SCALE];
    s->tuned[3] = s->r[VR_LOSS_RATE];
    return 1;
}

static int retuned(const State *s)
{
    return s->r[VR_D0] != s->tuned[0] || s->r[VR_JITTER_MEAN] != s->tuned[1] || s->r[VR_JITTER_SCALE] != s->tuned[2]
           || s->r[VR_LOSS_RATE] != s->tuned[3];
}

/* The Python channel's _step_packets over [t, t + h). */
static int step_packets(Channel *c, double t, double h)
{
    State *s = &c->s;
    Link *l = &s->link;
    int64_t end = nearest_tick(t + h);
    /* the sends due in [t, t + h), with the input as held over the step (a host that
       steps to every next_event_time makes that the value at each send) */
    for (; l->next_send < end; l->next_send += l->period)
        if (!send_packet(c, l->next_send)) return 0;
    deliver_until(l, end);
    publish_packets(s, end);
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

/* FMU_RELEASE: what an instance owns. */
static void release(Channel *c)
{
    free(c->s.h.t); free(c->s.h.v); free(c->s.link.flight.p);
    trace_free(&c->trace);
}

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
        const char *text = v[k] ? v[k] : "";
        if (strlen(text) >= sizeof ch->s.trace) {
            say(&ch->host, fmi2Error, "fmi2SetString: trace is longer than 4095 bytes");
            return fmi2Error;
        }
        strcpy(ch->s.trace, text);
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    Channel *ch = c;
    (void)noSetPrior;
    if (retuned(&ch->s) && !retune(ch, t)) return fmi2Error;
    if (ch->s.packet) return step_packets(ch, t, h) ? fmi2OK : fmi2Error;
    if (!sample(&ch->s, t)) {
        say(&ch->host, fmi2Error, "a step that starts before the newest sample, or no memory for one more");
        return fmi2Error;
    }
    publish(&ch->s, t + h);
    return fmi2OK;
}

/* FMU state: the State struct with copies of its history and of its packets in flight
   (a struct copy would share them); the trace is the instance's, read once. */
static State *state_copy(const State *from)
{
    State *to = malloc(sizeof *to);
    if (!to) return NULL;
    *to = *from;
    to->h.t = NULL; to->h.v = NULL; to->h.cap = 0;
    const Flight *flight = &from->link.flight;
    to->link.flight.p = malloc((flight->n ? flight->n : 1) * sizeof *flight->p);
    to->link.flight.cap = flight->n ? flight->n : 1;
    if (!to->link.flight.p || !history_reserve(&to->h, from->h.n ? from->h.n : 1)) {
        free(to->h.t); free(to->h.v); free(to->link.flight.p); free(to);
        return NULL;
    }
    memcpy(to->h.t, from->h.t, from->h.n * sizeof *from->h.t);
    memcpy(to->h.v, from->h.v, from->h.n * sizeof *from->h.v);
    memcpy(to->link.flight.p, flight->p, flight->n * sizeof *flight->p);
    return to;
}

static void state_free(State *s)
{
    if (!s) return;
    free(s->h.t); free(s->h.v); free(s->link.flight.p); free(s);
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
    free(ch->s.h.t); free(ch->s.h.v); free(ch->s.link.flight.p);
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

/* Serialized: the State struct (its pointers meaningless), the samples, the packets. */
static size_t serialized_size(const State *s)
{
    return sizeof *s + s->h.n * (sizeof *s->h.t + sizeof *s->h.v) + s->link.flight.n * sizeof(Packet);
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
    size_t at = sizeof *s;
    memcpy(bytes, s, sizeof *s);
    memcpy(bytes + at, s->h.t, s->h.n * sizeof *s->h.t);
    at += s->h.n * sizeof *s->h.t;
    memcpy(bytes + at, s->h.v, s->h.n * sizeof *s->h.v);
    at += s->h.n * sizeof *s->h.v;
    memcpy(bytes + at, s->link.flight.p, s->link.flight.n * sizeof(Packet));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte bytes[], size_t size, fmi2FMUstate *st)
{
    (void)c;
    if (size < sizeof(State)) return fmi2Error;
    State head;
    memcpy(&head, bytes, sizeof head);
    if (size != serialized_size(&head)) return fmi2Error;
    size_t at = sizeof head;
    head.h.t = (double *)(bytes + at);  /* read in place, then copied */
    at += head.h.n * sizeof *head.h.t;
    head.h.v = (double (*)[WIDTH])(bytes + at);
    at += head.h.n * sizeof *head.h.v;
    head.link.flight.p = (Packet *)(bytes + at);
    State *copy = state_copy(&head);
    if (!copy) return fmi2Error;
    *st = copy;
    return fmi2OK;
}
