/* The master's stepping loop in C: the same steps as orchestrator/loops/reference.py.
 *
 * Python builds the plan of one step (the operations of every stage, in order) once,
 * from the same tuples the reference loop runs, and calls teleop_steps() for each block
 * of communication points; a paced run waits for each point's wall time here, in C
 * (pace_point). The loop returns to Python when the block of rows is full,
 * when its wall-time budget is spent (so that observers see rows at least that often),
 * at the stop time, when asked to halt, or at the first FMI call whose status is worse
 * than fmi2Warning (Python then names the instance, the call and the time).
 *
 * Every floating-point value is computed as the reference loop computes it: a tick count
 * becomes seconds by one division (ticks < 2^53, so Python's int / int rounds the same),
 * and an announced event time becomes a tick by the exact rule of
 * teleopmodels.timebase.ticks_at_or_after, in 128-bit integers.
 */
#define _POSIX_C_SOURCE 200112L /* clock_gettime, clock_nanosleep */
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <string.h>
#include <time.h>

#define TICKS_PER_SECOND 1000000000LL
#define FMI2_WARNING 1

typedef int (*Transfer)(void *component, const unsigned *vr, size_t n, void *values);
typedef int (*DoStep)(void *component, double t, double h, int no_set_prior_state);
/* FMI 3.0: the transfers take the number of values beside the number of value references */
typedef int (*Transfer3)(void *instance, const unsigned *vr, size_t n_vr, void *values, size_t n_values);
typedef int (*DoStep3)(void *instance, double t, double h, bool no_set_prior_state, bool *event_handling_needed,
                       bool *terminate, bool *early_return, double *last_successful_time);
typedef int (*Call3)(void *instance);
typedef int (*Update3)(void *instance, bool *need_update, bool *terminate, bool *nominals_changed,
                       bool *values_changed, bool *next_defined, double *next_time);

enum { OP_FILL, OP_CAST_IN, OP_SET, OP_STEP, OP_GET, OP_CAST_OUT, OP_SET3, OP_STEP3, OP_GET3 };
/* The element type of a cast's typed buffer (the other side is the float64 value vector). */
enum { CT_INT32, CT_FLOAT32, CT_INT8, CT_UINT8, CT_INT16, CT_UINT16, CT_UINT32, CT_INT64, CT_BOOL };

/* What an FMI 3.0 step said: the layout of orchestrator.slave3.StepFlags, whose module
 * doc says what the master does with it; `why` as its constants. */
enum { WHY_STATUS, WHY_TERMINATED, WHY_EARLY, WHY_EVENT_MODE, WHY_UPDATE, WHY_STEP_MODE };
#define MAX_UPDATES 100
typedef struct {
    void *enter_event_mode, *update_discrete_states, *enter_step_mode;
    int32_t event_mode, why;
    bool event, terminate, early;
    double last;
} Step3;

/* Real-time pacing: the layout and the rules of orchestrator/loops/pacing.py. */
#define PACE_FLOOR 1e-7
#define PACE_PER_DECADE 100
#define PACE_BINS (1 + 10 * PACE_PER_DECADE)
typedef struct {
    double rtf, strict;
    int32_t started, in_overrun;
    double wall0;
    int64_t points;
    double lag_sum, lag_max;
    int64_t late, overruns;
    double overrun_due, longest_overrun, last_wall;
    int64_t behind_tick;
    double behind_by;
    int64_t histogram[PACE_BINS];
} Pace;

/* One operation of a step; the layout matches orchestrator/loops/native.py. */
typedef struct {
    int32_t kind;     /* OP_* */
    int32_t slave;    /* the instance's index: errors and the profile */
    void *fn;         /* SET, GET: the fmi2Set / fmi2Get function; STEP: fmi2DoStep */
    void *component;  /* SET, GET, STEP */
    const unsigned *vr;
    size_t n;         /* values moved */
    void *target;     /* FILL, CAST_OUT: double *; CAST_IN: the typed buffer; SET, GET: the call's buffer;
                         STEP3: its Step3 */
    const void *source; /* FILL: intptr_t indices into values; CAST_IN: double *; CAST_OUT: the typed buffer */
    size_t n_values;  /* SET3, GET3: the values moved (n: the value references) */
    int32_t ctype;    /* CAST_IN, CAST_OUT: the typed buffer's element type (CT_*) */
} Op;

typedef struct {
    /* the experiment, in ticks */
    int64_t start, stop, step, min_step;
    /* the value vector, and the entries of the next_event_time outputs (none: no events) */
    double *values;
    int64_t n_values;
    const intptr_t *events;
    int64_t n_events;
    const Op *ops;
    int64_t n_ops;
    /* set (to non-zero) from Python to end after the step in progress */
    volatile int32_t *halt;
    /* return after the first step that reaches this tick (live inputs are due there) */
    volatile int64_t *pause_at;
    /* seconds spent in each instance's FMI calls, or NULL (not profiled) */
    double *profile;
    /* real-time pacing, or NULL (as fast as it goes) */
    Pace *pace;
    /* the state: the tick reached, the steps taken */
    int64_t ticks, steps;
    /* the failed call: its operation, status and the time it names (s); the step's length (s) */
    int64_t failed_op;
    int32_t status;
    double failed_time, failed_h;
} Loop;

enum { GOING = 0, STOPPED = 1, HALTED = 2, FAILED = 3, BEHIND = 4, PAUSED = 5 };

static double seconds_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* pacing.wait: hold the point `tick` back until its wall time, then record its lag; 0
 * when a strict bound is passed. */
static int pace_point(Pace *p, int64_t start, int64_t tick, volatile int32_t *halt)
{
    double now = seconds_now();
    if (!p->started) {
        p->started = 1;
        p->wall0 = now;
    }
    const double due = p->wall0 + (double)(tick - start) / (double)TICKS_PER_SECOND / p->rtf;
    const int late = now > due;
    if (!late) {
        struct timespec ts;
        ts.tv_sec = (time_t)due;
        ts.tv_nsec = (long)((due - (double)ts.tv_sec) * 1e9);
        if (ts.tv_nsec >= 1000000000L) {
            ts.tv_sec += 1;
            ts.tv_nsec -= 1000000000L;
        }
        while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, NULL) != 0 && !*halt)
            ; /* woken by a signal that asks for no halt: sleep on */
        now = seconds_now();
    }
    const double lag = now > due ? now - due : 0.0;
    p->points += 1;
    p->lag_sum += lag;
    if (lag > p->lag_max)
        p->lag_max = lag;
    int bin = 0;
    if (lag > PACE_FLOOR) {
        bin = 1 + (int)(PACE_PER_DECADE * log10(lag / PACE_FLOOR));
        if (bin > PACE_BINS - 1)
            bin = PACE_BINS - 1;
    }
    p->histogram[bin] += 1;
    if (late) {
        p->late += 1;
        if (!p->in_overrun) {
            p->in_overrun = 1;
            p->overruns += 1;
            p->overrun_due = due;
        }
        if (now - p->overrun_due > p->longest_overrun)
            p->longest_overrun = now - p->overrun_due;
    } else {
        p->in_overrun = 0;
    }
    p->last_wall = now;
    if (p->strict > 0 && lag > p->strict) {
        p->behind_tick = tick;
        p->behind_by = lag;
        return 0;
    }
    return 1;
}

/* teleopmodels.timebase.ticks_at_or_after: the first tick at or after `seconds`, or the
 * nearest tick when it is within 1/1000 tick of it. 0 when `seconds` is not finite.
 * Beyond +-2^62 ticks the answer saturates (past any stop time). */
static int at_or_after(double seconds, int64_t *out)
{
    const int64_t far = (int64_t)1 << 62;
    if (!isfinite(seconds))
        return 0;
    double a = fabs(seconds);
    int e;
    int64_t mantissa = (int64_t)ldexp(frexp(a, &e), 53); /* a = mantissa 2^(e - 53), exactly */
    e -= 53;
    __int128 n = (__int128)mantissa * TICKS_PER_SECOND;  /* the exact ticks: n 2^e */
    __int128 whole, rest, unit;
    int64_t result;
    if (mantissa == 0) {
        result = 0;
    } else if (e >= 0) {
        result = (e > 40 || (n << e) > far) ? far : (int64_t)(n << e);
    } else if (-e > 100) { /* below 2^-17 ticks: the nearest tick, 0 */
        result = 0;
    } else {
        unit = (__int128)1 << -e;
        whole = n >> -e;
        rest = n - (whole << -e);                     /* exact = whole + rest / unit */
        __int128 nearest = whole + (2 * rest > unit || (2 * rest == unit && (whole & 1)));
        __int128 off = rest - (nearest - whole) * unit; /* (exact - nearest) * unit */
        if (off < 0)
            off = -off;
        if (1000 * off <= unit)
            whole = nearest;                          /* within 1/1000 tick: that tick */
        else if (seconds > 0 && rest != 0)
            whole += 1;                               /* the ceiling (of -a: -floor(a)) */
        result = whole > far ? far : (int64_t)whole;
    }
    *out = seconds < 0 ? -result : result;
    return 1;
}

/* One loop per element type, chosen once per cast: IN(T) is dst[i] = src[i] into the
 * typed buffer as numpy's unsafe cast does it, OUT(T) the way back (exact: every such
 * value is a double). A Boolean is 0 or 1 either way. */
#define CAST_CASES(IN_OR_OUT)                                                                \
    case CT_INT32: IN_OR_OUT(int32_t); break;                                                \
    case CT_FLOAT32: IN_OR_OUT(float); break;                                                \
    case CT_INT8: IN_OR_OUT(int8_t); break;                                                  \
    case CT_UINT8: IN_OR_OUT(uint8_t); break;                                                \
    case CT_INT16: IN_OR_OUT(int16_t); break;                                                \
    case CT_UINT16: IN_OR_OUT(uint16_t); break;                                              \
    case CT_UINT32: IN_OR_OUT(uint32_t); break;                                              \
    case CT_INT64: IN_OR_OUT(int64_t); break;                                                \
    case CT_BOOL: IN_OR_OUT(bool); break;

static void cast_in(void *target, const double *src, size_t n, int ctype)
{
#define IN(T) for (size_t i = 0; i < n; ++i) ((T *)target)[i] = (T)src[i]
    switch (ctype) { CAST_CASES(IN) }
#undef IN
}

static void cast_out(double *dst, const void *source, size_t n, int ctype)
{
#define OUT(T) for (size_t i = 0; i < n; ++i) dst[i] = (double)((const T *)source)[i]
    switch (ctype) { CAST_CASES(OUT) }
#undef OUT
}

/* fmi3DoStep and what its flags ask (orchestrator.slave3): the status, or fmi3Discard
 * for a model that ended itself, fmi3Error for an early return. */
static int step3(const Op *op, double t, double h)
{
    Step3 *s = (Step3 *)op->target;
    s->why = WHY_STATUS;
    int status = ((DoStep3)op->fn)(op->component, t, h, true, &s->event, &s->terminate, &s->early, &s->last);
    if (status > FMI2_WARNING)
        return status;
    if (s->early) {
        s->why = WHY_EARLY;
        return 3;
    }
    if (s->terminate) {
        s->why = WHY_TERMINATED;
        return 2;
    }
    if (!(s->event && s->event_mode))
        return status;
    s->last = t + h;
    status = ((Call3)s->enter_event_mode)(op->component);
    if (status > FMI2_WARNING) {
        s->why = WHY_EVENT_MODE;
        return status;
    }
    bool need = false, term = false, nominals, changed, defined;
    double next;
    int k;
    for (k = 0; k < MAX_UPDATES; ++k) {
        status = ((Update3)s->update_discrete_states)(op->component, &need, &term, &nominals, &changed, &defined, &next);
        if (status > FMI2_WARNING) {
            s->why = WHY_UPDATE;
            return status;
        }
        if (term) {
            s->why = WHY_TERMINATED;
            return 2;
        }
        if (!need)
            break;
    }
    if (k == MAX_UPDATES) {
        s->why = WHY_UPDATE;
        return 3;
    }
    status = ((Call3)s->enter_step_mode)(op->component);
    if (status > FMI2_WARNING)
        s->why = WHY_STEP_MODE;
    return status;
}

static int fail(Loop *L, int64_t op, int status, double t, double h)
{
    L->failed_op = op;
    L->status = status;
    L->failed_time = t;
    L->failed_h = h;
    return FAILED;
}

/* One communication step from L->ticks to `next`; GOING, or FAILED. */
static int one_step(Loop *L, int64_t next)
{
    const double t = (double)L->ticks / (double)TICKS_PER_SECOND;
    const double h = (double)(next - L->ticks) / (double)TICKS_PER_SECOND;
    double *values = L->values;
    for (int64_t k = 0; k < L->n_ops; ++k) {
        const Op *op = &L->ops[k];
        double t0 = L->profile ? seconds_now() : 0.0;
        int status = 0;
        switch (op->kind) {
        case OP_FILL: {
            double *dst = (double *)op->target;
            const intptr_t *idx = (const intptr_t *)op->source;
            for (size_t i = 0; i < op->n; ++i)
                dst[i] = values[idx[i]];
            continue;
        }
        case OP_CAST_IN:
            cast_in(op->target, (const double *)op->source, op->n, op->ctype);
            continue;
        case OP_CAST_OUT:
            cast_out((double *)op->target, op->source, op->n, op->ctype);
            continue;
        case OP_SET3:
            status = ((Transfer3)op->fn)(op->component, op->vr, op->n, op->target, op->n_values);
            if (status > FMI2_WARNING)
                return fail(L, k, status, t, h);
            break;
        case OP_STEP3:
            status = step3(op, t, h);
            if (status > FMI2_WARNING)
                return fail(L, k, status, t, h);
            break;
        case OP_GET3:
            status = ((Transfer3)op->fn)(op->component, op->vr, op->n, op->target, op->n_values);
            if (status > FMI2_WARNING)
                return fail(L, k, status, t + h, h);
            break;
        case OP_SET:
            status = ((Transfer)op->fn)(op->component, op->vr, op->n, op->target);
            if (status > FMI2_WARNING)
                return fail(L, k, status, t, h);
            break;
        case OP_STEP:
            status = ((DoStep)op->fn)(op->component, t, h, 1);
            if (status > FMI2_WARNING)
                return fail(L, k, status, t, h);
            break;
        case OP_GET:
            status = ((Transfer)op->fn)(op->component, op->vr, op->n, op->target);
            if (status > FMI2_WARNING)
                return fail(L, k, status, t + h, h);
            break;
        }
        if (L->profile)
            L->profile[op->slave] += seconds_now() - t0;
    }
    return GOING;
}

/* The next communication point after L->ticks: the nominal grid, or the first announced
 * event before it, at least min_step on (unless that passes the stop time). */
static int64_t next_point(const Loop *L)
{
    int64_t next = L->start + ((L->ticks - L->start) / L->step + 1) * L->step;
    if (next > L->stop)
        next = L->stop;
    if (L->n_events) {
        double ev = L->values[L->events[0]];
        for (int64_t i = 1; i < L->n_events; ++i) { /* Python's min(): the first NaN wins */
            double v = L->values[L->events[i]];
            if (v < ev)
                ev = v;
        }
        int64_t tick;
        if (at_or_after(ev, &tick) && L->ticks < tick && tick < next)
            next = tick;
    }
    if (next - L->ticks < L->min_step && next != L->stop)
        next = L->ticks + L->min_step < L->stop ? L->ticks + L->min_step : L->stop;
    return next;
}

/* Steps until `max_rows` communication points are done, `budget` seconds of wall time
 * have passed (read every 64 steps), the stop time, a halt, a failure or (paced, with a
 * strict bound) a lag past the bound, or the first point at or after *pause_at. After
 * each step, its tick and the value vector are row r of `ticks` and `rows` (max_rows x
 * n_values). Returns GOING, STOPPED, HALTED, FAILED, BEHIND or PAUSED; *done is the
 * rows written. */
int teleop_steps(Loop *L, int64_t *ticks, double *rows, int64_t max_rows, double budget, int64_t *done)
{
    const double deadline = seconds_now() + budget;
    const size_t width = (size_t)L->n_values * sizeof(double);
    int64_t r = 0;
    int state = GOING;
    while (r < max_rows) {
        if (L->ticks >= L->stop) {
            state = STOPPED;
            break;
        }
        if (*L->halt) {
            state = HALTED;
            break;
        }
        int64_t next = next_point(L);
        if (one_step(L, next) == FAILED) {
            state = FAILED;
            break;
        }
        const int on_time = L->pace ? pace_point(L->pace, L->start, next, L->halt) : 1;
        L->ticks = next;
        L->steps += 1;
        ticks[r] = next;
        memcpy(rows + (size_t)r * (size_t)L->n_values, L->values, width);
        r += 1;
        if (!on_time) {
            state = BEHIND;
            break;
        }
        if (next >= *L->pause_at && next < L->stop) {
            state = PAUSED;
            break;
        }
        if (!(r & 63) && seconds_now() >= deadline)
            break;
    }
    if (state == GOING && L->ticks >= L->stop)
        state = STOPPED;
    *done = r;
    return state;
}

/* ticks_at_or_after, for the tests. */
int teleop_at_or_after(double seconds, int64_t *out) { return at_or_after(seconds, out); }

/* FMI calls that do nothing: `bench` steps a plan on them to measure a loop's own cost. */
int teleop_noop_transfer(void *component, const unsigned *vr, size_t n, void *values)
{
    (void)component; (void)vr; (void)n; (void)values;
    return 0;
}

int teleop_noop_step(void *component, double t, double h, int no_set_prior_state)
{
    (void)component; (void)t; (void)h; (void)no_set_prior_state;
    return 0;
}
