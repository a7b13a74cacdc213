/*
 * HandOperatorC: the operator's hand of teleopmodels/hand.py in C, the twin of the
 * pythonfmu HandOperator (same variables and value references, see hand_operator.xml):
 * a point mass pulled to a reference of up to 4 minimum-jerk moves by the muscles and
 * holding the master tip through the grip, integrated by classical RK4 with the tip
 * held over the step. Every expression is evaluated in the Python model's order, so
 * the two agree to the bit.
 */
#include <math.h>

#include "fmu_common.h"

#define SLOTS 4

/* Value references: Reals, except the Integers substeps (7) and moves (8) and the
   Boolean drag (29). Move i's start, duration, x, y are at 9 + 4 (i - 1) + 0..3. */
enum {
    VR_M, VR_K, VR_B, VR_KG, VR_BG, VR_L1, VR_L2, VR_SUBSTEPS, VR_MOVES, VR_MOVE,
    VR_Q1 = VR_MOVE + 4 * SLOTS, VR_Q2, VR_DQ1, VR_DQ2, VR_DRAG, VR_X_DRAG1, VR_X_DRAG2,
    VR_F1, VR_F2, VR_X_HAND1, VR_X_HAND2, VR_X_REF1, VR_X_REF2,
    N_VR
};

static const char *const NAMES[N_VR] = {
    "m", "k", "b", "kg", "bg", "l1", "l2", "substeps", "moves",
    "move_start[1]", "move_duration[1]", "move_x[1]", "move_y[1]",
    "move_start[2]", "move_duration[2]", "move_x[2]", "move_y[2]",
    "move_start[3]", "move_duration[3]", "move_x[3]", "move_y[3]",
    "move_start[4]", "move_duration[4]", "move_x[4]", "move_y[4]",
    "q[1]", "q[2]", "dq[1]", "dq[2]", "drag", "x_drag[1]", "x_drag[2]",
    "F[1]", "F[2]", "x_hand[1]", "x_hand[2]", "x_ref[1]", "x_ref[2]"};

/* teleopmodels.hand.HandParams and Move */
typedef struct { double m, k, b, kg, bg; } Params;
typedef struct { double start, duration, x, y; } Move;

typedef struct {
    double r[N_VR];
    int substeps, moves, drag, initializing;
    double start_time;
    /* taken at initialization: the impedance, the moves, the reference's start (the
       master's initial tip); the hand's position and velocity */
    Params p;
    Move move[SLOTS];
    int used;
    double x0[2], xh[2], vh[2];
} State;

typedef struct {
    State s;
    Host host;
} Hand;

/* The master tip's position and velocity (teleopmodels.arm: tip_position, jacobian). */
static void tip(const State *s, double x[2], double v[2])
{
    const double *r = s->r;
    const double l1 = r[VR_L1], l2 = r[VR_L2], q1 = r[VR_Q1], q2 = r[VR_Q2];
    const double s1 = sin(q1), c1 = cos(q1), s12 = sin(q1 + q2), c12 = cos(q1 + q2);
    const double j11 = -l1 * s1 - l2 * s12, j12 = -l2 * s12, j21 = l1 * c1 + l2 * c12, j22 = l2 * c12;
    x[0] = l1 * cos(q1) + l2 * cos(q1 + q2);
    x[1] = l1 * sin(q1) + l2 * sin(q1 + q2);
    v[0] = j11 * r[VR_DQ1] + j12 * r[VR_DQ2];
    v[1] = j21 * r[VR_DQ1] + j22 * r[VR_DQ2];
}

/* The moves and start point the reference follows now (HandOperator._reference): the
   pointer held while drag is true. */
static int moves_now(const State *s, const Move **moves, double x0[2])
{
    *moves = s->move;
    if (s->drag) {
        x0[0] = s->r[VR_X_DRAG1];
        x0[1] = s->r[VR_X_DRAG2];
        return 0;
    }
    x0[0] = s->x0[0];
    x0[1] = s->x0[1];
    return s->used;
}

/* teleopmodels.hand.reference: position and velocity of the reference at t */
static void reference(const Move *moves, int n, const double x0[2], double t, double x[2], double v[2])
{
    double px = x0[0], py = x0[1];
    for (int i = 0; i < n; i++) {
        const Move *mv = &moves[i];
        if (t < mv->start) break;
        if (mv->duration > 0.0 && t < mv->start + mv->duration) {
            const double sc = (t - mv->start) / mv->duration, s2 = sc * sc; /* _min_jerk */
            const double f = s2 * sc * (10.0 + sc * (-15.0 + 6.0 * sc));
            const double df = 30.0 * s2 * (1.0 + sc * (-2.0 + sc));
            const double dx = mv->x - px, dy = mv->y - py;
            x[0] = px + dx * f;
            x[1] = py + dy * f;
            v[0] = dx * df / mv->duration;
            v[1] = dy * df / mv->duration;
            return;
        }
        px = mv->x;
        py = mv->y;
    }
    x[0] = px;
    x[1] = py;
    v[0] = v[1] = 0.0;
}

/* teleopmodels.hand.grip_force */
static void grip_force(const Params *p, const double xh[2], const double vh[2], const double xm[2],
                       const double vm[2], double f[2])
{
    f[0] = p->kg * (xh[0] - xm[0]) + p->bg * (vh[0] - vm[0]);
    f[1] = p->kg * (xh[1] - xm[1]) + p->bg * (vh[1] - vm[1]);
}

/* teleopmodels.hand._rates: the hand's acceleration at t (its velocity is v itself) */
static void acceleration(const Params *p, const Move *moves, int n, const double x0[2], double t,
                         const double x[2], const double v[2], const double xm[2], const double vm[2], double a[2])
{
    double rx[2], rv[2], f[2];
    reference(moves, n, x0, t, rx, rv);
    grip_force(p, x, v, xm, vm, f);
    a[0] = (p->k * (rx[0] - x[0]) + p->b * (rv[0] - v[0]) - f[0]) / p->m;
    a[1] = (p->k * (rx[1] - x[1]) + p->b * (rv[1] - v[1]) - f[1]) / p->m;
}

/* teleopmodels.hand.hand_step: RK4 over the substeps, the tip held */
static void hand_step(State *s, double t, double h)
{
    const Move *moves;
    double x0[2], xm[2], vm[2];
    const int n = moves_now(s, &moves, x0);
    tip(s, xm, vm);
    const double dt = h / s->substeps;
    double *x = s->xh, *v = s->vh;
    for (int i = 0; i < s->substeps; i++) {
        const double ts = t + i * dt;
        double k1v[2], k2v[2], k3v[2], k4v[2], k1x[2], k2x[2], k3x[2], k4x[2], xa[2], va[2];
        k1x[0] = v[0]; k1x[1] = v[1];
        acceleration(&s->p, moves, n, x0, ts, x, v, xm, vm, k1v);
        for (int j = 0; j < 2; j++) { xa[j] = x[j] + dt / 2 * k1x[j]; va[j] = v[j] + dt / 2 * k1v[j]; }
        k2x[0] = va[0]; k2x[1] = va[1];
        acceleration(&s->p, moves, n, x0, ts + dt / 2, xa, va, xm, vm, k2v);
        for (int j = 0; j < 2; j++) { xa[j] = x[j] + dt / 2 * k2x[j]; va[j] = v[j] + dt / 2 * k2v[j]; }
        k3x[0] = va[0]; k3x[1] = va[1];
        acceleration(&s->p, moves, n, x0, ts + dt / 2, xa, va, xm, vm, k3v);
        for (int j = 0; j < 2; j++) { xa[j] = x[j] + dt * k3x[j]; va[j] = v[j] + dt * k3v[j]; }
        k4x[0] = va[0]; k4x[1] = va[1];
        acceleration(&s->p, moves, n, x0, ts + dt, xa, va, xm, vm, k4v);
        const double sixth = dt / 6.0; /* _rk4_sum */
        for (int j = 0; j < 2; j++) {
            x[j] = x[j] + sixth * (k1x[j] + 2.0 * k2x[j] + 2.0 * k3x[j] + k4x[j]);
            v[j] = v[j] + sixth * (k1v[j] + 2.0 * k2v[j] + 2.0 * k3v[j] + k4v[j]);
        }
    }
}

/* HandOperator._publish: the outputs at t */
static void publish(State *s, double t)
{
    const Move *moves;
    double x0[2], xm[2], vm[2], xr[2], vr[2];
    tip(s, xm, vm);
    grip_force(&s->p, s->xh, s->vh, xm, vm, &s->r[VR_F1]);
    s->r[VR_X_HAND1] = s->xh[0];
    s->r[VR_X_HAND2] = s->xh[1];
    const int n = moves_now(s, &moves, x0);
    reference(moves, n, x0, t, xr, vr);
    s->r[VR_X_REF1] = xr[0];
    s->r[VR_X_REF2] = xr[1];
}

static void defaults(State *s)
{
    static const double start[N_VR] = {
        [VR_M] = 1.5, [VR_K] = 300.0, [VR_B] = 15.0, [VR_KG] = 2000.0, [VR_BG] = 20.0, [VR_L1] = 0.87,
        [VR_L2] = 0.76, [VR_MOVE + 1] = 1.0, [VR_MOVE + 5] = 1.0, [VR_MOVE + 9] = 1.0, [VR_MOVE + 13] = 1.0};
    memset(s, 0, sizeof *s);
    memcpy(s->r, start, sizeof start);
    s->substeps = 1;
    s->p = (Params){1.5, 300.0, 15.0, 2000.0, 20.0};
}

/* HandOperator.initialize: the checks, in its order and words; the moves and the
   impedance taken, the hand at the master's tip, at rest; the outputs at the start */
static int initialize(Hand *x)
{
    const Host *h = &x->host;
    State *s = &x->s;
    const double *r = s->r;
    static const int positive[] = {VR_M, VR_L1, VR_L2}, nonnegative[] = {VR_K, VR_B, VR_KG, VR_BG};
    for (size_t i = 0; i < 3; i++)
        if (!(r[positive[i]] > 0.0)) return refuse(h, NAMES[positive[i]], "positive", r[positive[i]]);
    for (size_t i = 0; i < 4; i++)
        if (!(r[nonnegative[i]] >= 0.0)) return refuse(h, NAMES[nonnegative[i]], "0 or more", r[nonnegative[i]]);
    if (s->substeps < 1) return refuse(h, "substeps", "1 or more", s->substeps);
    if (s->moves < 0 || s->moves > SLOTS) return refuse(h, "moves", "0 to 4", s->moves);
    for (int i = 0; i < s->moves; i++) {
        const double *m = &r[VR_MOVE + 4 * i];
        s->move[i] = (Move){m[0], m[1], m[2], m[3]};
        if (!(m[1] >= 0.0)) return refuse(h, NAMES[VR_MOVE + 4 * i + 1], "0 or more", m[1]);
        if (i > 0 && !(m[0] >= s->move[i - 1].start + s->move[i - 1].duration)) {
            char what[48];
            snprintf(what, sizeof what, "at or after the end of move %d", i);
            return refuse(h, NAMES[VR_MOVE + 4 * i], what, m[0]);
        }
    }
    s->used = s->moves;
    s->p = (Params){r[VR_M], r[VR_K], r[VR_B], r[VR_KG], r[VR_BG]};
    double v[2];
    tip(s, s->x0, v);
    s->xh[0] = s->x0[0];
    s->xh[1] = s->x0[1];
    s->vh[0] = s->vh[1] = 0.0;
    publish(s, s->start_time);
    return 1;
}

FMU_COMMON_FUNCTIONS
FMU_NO_STRINGS
FMU_STATE_FUNCTIONS(Hand, State, s)

static void on_instantiate(Hand *x) { defaults(&x->s); }

FMU_INSTANCE_FUNCTIONS(Hand, "HandOperatorC", on_instantiate)

FMU_LIFECYCLE_FUNCTIONS(Hand, initialize, defaults)

static int is_real(fmi2ValueReference vr) { return vr < N_VR && vr != VR_SUBSTEPS && vr != VR_MOVES && vr != VR_DRAG; }
/* the parameters and the inputs */
static int settable(fmi2ValueReference vr) { return is_real(vr) && vr < VR_F1; }

FMU_REAL_FUNCTIONS(Hand, initialize, is_real, settable, NAMES, N_VR)

static int *integer(State *s, fmi2ValueReference vr)
{
    return vr == VR_SUBSTEPS ? &s->substeps : vr == VR_MOVES ? &s->moves : NULL;
}

FMU_INTEGER_FUNCTIONS(Hand, integer, NAMES, N_VR)

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{
    Hand *x = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_DRAG) return refuse_access(&x->host, "fmi2GetBoolean", vr[i], NAMES, N_VR);
        v[i] = x->s.drag ? fmi2True : fmi2False;
    }
    return fmi2OK;
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{
    Hand *x = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != VR_DRAG) return refuse_access(&x->host, "fmi2SetBoolean", vr[i], NAMES, N_VR);
        x->s.drag = v[i] != fmi2False;
    }
    return fmi2OK;
}

/* HandOperator.do_step: the hand over the step, the outputs at its end */
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    (void)noSetPrior;
    State *s = &((Hand *)c)->s;
    hand_step(s, t, h);
    publish(s, t + h);
    return fmi2OK;
}
