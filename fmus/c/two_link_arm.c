/*
 * TwoLinkArmC: the planar 2-link arm of teleopmodels/arm.py, written in C against
 * the FMI 2.0 Co-Simulation headers, as a model "exported by another tool" that
 * swaps in for the pythonfmu TwoLinkArm (same variable names, units and meaning,
 * see two_link_arm.xml beside this file).
 *
 *   M(q) q'' + C(q, q') q' + G(q) + fv q' + fc sign(q') = tau + J(q)^T F
 *
 * z = ((m1+m2) l1^2, m2 l2^2, m2 l1 l2, (m1+m2) l1, m2 l2); q1 from the horizontal,
 * q2 relative to link 1, gravity along -y. Uncertainty additive (1) uses
 * M(z_true + aM sin(wM t) z_nom) (likewise C, G: M, C, G are linear in z), literal (2)
 * M((1 + aM sin(wM t)) z_nom). doStep integrates by classical RK4 with the inputs
 * held, in `substeps` equal substeps; ddq is the acceleration at the end of the
 * step, or with ddq_mode = 1 the step average (dq(t+h) - dq(t)) / h (0 before the
 * first step). Inputs set before doStep(t, h) are held over it.
 */
#include <math.h>

#include "fmu_common.h"

/* Value references: the order of two_link_arm.xml. */
enum {
    VR_M1, VR_M2, VR_L1, VR_L2, VR_G, VR_FV1, VR_FV2, VR_FC1, VR_FC2,
    VR_UNCERTAINTY, /* Integer */
    VR_AM, VR_WM, VR_AC, VR_WC, VR_AG, VR_WG,
    VR_ZNOM1, VR_ZNOM2, VR_ZNOM3, VR_ZNOM4, VR_ZNOM5,
    VR_Q01, VR_Q02, VR_DQ01, VR_DQ02,
    VR_SUBSTEPS, /* Integer */
    VR_TAU1, VR_TAU2, VR_F1, VR_F2,
    VR_Q1, VR_Q2, VR_DQ1, VR_DQ2, VR_DDQ1, VR_DDQ2,
    VR_DDQ_MODE, /* Integer, last: added after the outputs, which keep their references */
    N_VR
};

typedef struct {
    double r[N_VR]; /* every Real variable by value reference (Integer slots unused) */
    int uncertainty, substeps, ddq_mode;
} State;

typedef struct {
    State s;
    Host host;
    int initializing; /* outputs follow the initial-state parameters until the first step */
} Arm;

static double sgn(double x) { return x > 0.0 ? 1.0 : (x < 0.0 ? -1.0 : 0.0); }

/* The z of M, C and G at time t (see the file comment). */
static void effective_z(const State *s, double t, double zm[5], double zc[5], double zg[5])
{
    const double *r = s->r;
    double zt[5], km, kc, kg;
    const double *zn = &r[VR_ZNOM1];
    zt[0] = (r[VR_M1] + r[VR_M2]) * r[VR_L1] * r[VR_L1];
    zt[1] = r[VR_M2] * r[VR_L2] * r[VR_L2];
    zt[2] = r[VR_M2] * r[VR_L1] * r[VR_L2];
    zt[3] = (r[VR_M1] + r[VR_M2]) * r[VR_L1];
    zt[4] = r[VR_M2] * r[VR_L2];
    if (s->uncertainty == 0) {
        memcpy(zm, zt, sizeof zt); memcpy(zc, zt, sizeof zt); memcpy(zg, zt, sizeof zt);
        return;
    }
    km = r[VR_AM] * sin(r[VR_WM] * t);
    kc = r[VR_AC] * sin(r[VR_WC] * t);
    kg = r[VR_AG] * sin(r[VR_WG] * t);
    for (int i = 0; i < 5; i++) {
        const double base = s->uncertainty == 2 ? zn[i] : zt[i];
        zm[i] = base + km * zn[i];
        zc[i] = base + kc * zn[i];
        zg[i] = base + kg * zn[i];
    }
}

/* q'' = M^-1 (tau + J^T F - C q' - G - fv q' - fc sign(q')). */
static void accel(const State *s, const double zm[5], const double zc[5], const double zg[5],
                  double q1, double q2, double v1, double v2, double out[2])
{
    const double *r = s->r;
    const double g = r[VR_G], l1 = r[VR_L1], l2 = r[VR_L2];
    const double c2 = zm[2] * cos(q2);
    const double m11 = zm[0] + zm[1] + 2.0 * c2, m12 = zm[1] + c2, m22 = zm[1];
    const double h = zc[2] * sin(q2);
    const double c11 = -h * v2, c12 = -h * (v1 + v2), c21 = h * v1;
    const double g12 = zg[4] * g * cos(q1 + q2);
    const double g1 = zg[3] * g * cos(q1) + g12, g2 = g12;
    const double s1 = sin(q1), co1 = cos(q1), s12 = sin(q1 + q2), co12 = cos(q1 + q2);
    const double j11 = -l1 * s1 - l2 * s12, j12 = -l2 * s12, j21 = l1 * co1 + l2 * co12, j22 = l2 * co12;
    const double fx = r[VR_F1], fy = r[VR_F2];
    const double r1 = r[VR_TAU1] + j11 * fx + j21 * fy - c11 * v1 - c12 * v2 - g1 - r[VR_FV1] * v1 - r[VR_FC1] * sgn(v1);
    const double r2 = r[VR_TAU2] + j12 * fx + j22 * fy - c21 * v1 - g2 - r[VR_FV2] * v2 - r[VR_FC2] * sgn(v2);
    const double det = m11 * m22 - m12 * m12;
    out[0] = (m22 * r1 - m12 * r2) / det;
    out[1] = (m11 * r2 - m12 * r1) / det;
}

static int rk4(State *s, double t, double h)
{
    double *r = s->r;
    double q1 = r[VR_Q1], q2 = r[VR_Q2], v1 = r[VR_DQ1], v2 = r[VR_DQ2];
    double z0[3][5], zmid[3][5], zend[3][5], a[2], b[2], c[2], d[2];
    const double dt = h / s->substeps;
    effective_z(s, t, zend[0], zend[1], zend[2]);
    for (int i = 0; i < s->substeps; i++) {
        const double ts = t + i * dt, hd = 0.5 * dt;
        memcpy(z0, zend, sizeof z0);
        effective_z(s, ts + hd, zmid[0], zmid[1], zmid[2]);
        effective_z(s, ts + dt, zend[0], zend[1], zend[2]);
        accel(s, z0[0], z0[1], z0[2], q1, q2, v1, v2, a);
        const double w1 = v1 + hd * a[0], w2 = v2 + hd * a[1];
        accel(s, zmid[0], zmid[1], zmid[2], q1 + hd * v1, q2 + hd * v2, w1, w2, b);
        const double x1 = v1 + hd * b[0], x2 = v2 + hd * b[1];
        accel(s, zmid[0], zmid[1], zmid[2], q1 + hd * w1, q2 + hd * w2, x1, x2, c);
        const double u1 = v1 + dt * c[0], u2 = v2 + dt * c[1];
        accel(s, zend[0], zend[1], zend[2], q1 + dt * x1, q2 + dt * x2, u1, u2, d);
        const double s6 = dt / 6.0;
        q1 += s6 * (v1 + 2.0 * w1 + 2.0 * x1 + u1);
        q2 += s6 * (v2 + 2.0 * w2 + 2.0 * x2 + u2);
        v1 += s6 * (a[0] + 2.0 * b[0] + 2.0 * c[0] + d[0]);
        v2 += s6 * (a[1] + 2.0 * b[1] + 2.0 * c[1] + d[1]);
    }
    accel(s, zend[0], zend[1], zend[2], q1, q2, v1, v2, a);
    if (!(isfinite(q1) && isfinite(q2) && isfinite(v1) && isfinite(v2) && isfinite(a[0]) && isfinite(a[1])))
        return 0;
    if (s->ddq_mode == 1) {
        a[0] = (v1 - r[VR_DQ1]) / h;
        a[1] = (v2 - r[VR_DQ2]) / h;
    }
    r[VR_Q1] = q1; r[VR_Q2] = q2; r[VR_DQ1] = v1; r[VR_DQ2] = v2; r[VR_DDQ1] = a[0]; r[VR_DDQ2] = a[1];
    return 1;
}

static void defaults(State *s)
{
    static const double start[VR_SUBSTEPS] = {
        2.51, 1.32, 0.87, 0.76, 9.8, 0.3, 0.3, 0.2, 0.2, 0.0,
        0.1, 2.0, 0.08, 3.0, 0.05, 3.0, 2.5, 0.7, 0.8, 3.0, 0.8, 0.0, 0.0, 0.0, 0.0};
    memset(s, 0, sizeof *s);
    memcpy(s->r, start, sizeof start);
    s->uncertainty = 1;
    s->substeps = 1;
}

/* The outputs before the first step: the initial state, ddq = 0. */
static void publish_initial(State *s)
{
    s->r[VR_Q1] = s->r[VR_Q01]; s->r[VR_Q2] = s->r[VR_Q02];
    s->r[VR_DQ1] = s->r[VR_DQ01]; s->r[VR_DQ2] = s->r[VR_DQ02];
    s->r[VR_DDQ1] = s->r[VR_DDQ2] = 0.0;
}

FMU_COMMON_FUNCTIONS
FMU_NO_STRINGS
FMU_STATE_FUNCTIONS(Arm, State, s)

static void on_instantiate(Arm *a)
{
    defaults(&a->s);
    publish_initial(&a->s);
}

FMU_INSTANCE_FUNCTIONS(Arm, "TwoLinkArmC", on_instantiate)

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real start,
                               fmi2Boolean stopDef, fmi2Real stop)
{
    (void)c; (void)tolDef; (void)tol; (void)start; (void)stopDef; (void)stop;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    ((Arm *)c)->initializing = 1;
    return fmi2OK;
}

/* The parameter checks of the Python arm (fmu_two_link_arm.py), same names and
   conditions; written as !(x > 0) so that NaN is refused too. */
static int parameters_in_range(Arm *a)
{
    static const struct { int vr; const char *name; } positive[] = {
        {VR_M1, "m1"}, {VR_M2, "m2"}, {VR_L1, "l1"}, {VR_L2, "l2"}};
    static const struct { int vr; const char *name; } at_least_zero[] = {
        {VR_FV1, "fv[1]"}, {VR_FV2, "fv[2]"}, {VR_FC1, "fc[1]"}, {VR_FC2, "fc[2]"}};
    const double *r = a->s.r;
    size_t i;
    for (i = 0; i < sizeof positive / sizeof positive[0]; i++)
        if (!(r[positive[i].vr] > 0.0)) return refuse(&a->host, positive[i].name, "positive", r[positive[i].vr]);
    for (i = 0; i < sizeof at_least_zero / sizeof at_least_zero[0]; i++)
        if (!(r[at_least_zero[i].vr] >= 0.0)) return refuse(&a->host, at_least_zero[i].name, "0 or more", r[at_least_zero[i].vr]);
    if (a->s.substeps < 1) return refuse(&a->host, "substeps", "1 or more", a->s.substeps);
    return 1;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    Arm *a = c;
    if (!parameters_in_range(a)) return fmi2Error;
    if (a->s.uncertainty < 0 || a->s.uncertainty > 2) {
        refuse_option(&a->host, "uncertainty", "0 none; 1 additive; 2 literal", a->s.uncertainty);
        return fmi2Error;
    }
    if (a->s.ddq_mode != 0 && a->s.ddq_mode != 1) {
        refuse_option(&a->host, "ddq_mode", "0 end_of_step; 1 step_average", a->s.ddq_mode);
        return fmi2Error;
    }
    publish_initial(&a->s);
    a->initializing = 0;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) { (void)c; return fmi2OK; }

fmi2Status fmi2Reset(fmi2Component c)
{
    Arm *a = c;
    defaults(&a->s);
    publish_initial(&a->s);
    a->initializing = 0;
    return fmi2OK;
}

/* Variable names by value reference, as in two_link_arm.xml. */
static const char *const NAMES[N_VR] = {
    "m1", "m2", "l1", "l2", "g", "fv[1]", "fv[2]", "fc[1]", "fc[2]", "uncertainty",
    "aM", "wM", "aC", "wC", "aG", "wG", "z_nom[1]", "z_nom[2]", "z_nom[3]", "z_nom[4]", "z_nom[5]",
    "q0[1]", "q0[2]", "dq0[1]", "dq0[2]", "substeps", "tau[1]", "tau[2]", "F[1]", "F[2]",
    "q[1]", "q[2]", "dq[1]", "dq[2]", "ddq[1]", "ddq[2]", "ddq_mode"};

FMU_NONE_OF(Boolean, Arm, NAMES, N_VR)

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Arm *a = c;
    if (a->initializing) publish_initial(&a->s);
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= N_VR || vr[i] == VR_UNCERTAINTY || vr[i] == VR_SUBSTEPS || vr[i] == VR_DDQ_MODE)
            return refuse_access(&a->host, "fmi2GetReal", vr[i], NAMES, N_VR);
        v[i] = a->s.r[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Arm *a = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] >= VR_Q1 || vr[i] == VR_UNCERTAINTY || vr[i] == VR_SUBSTEPS)
            return refuse_access(&a->host, "fmi2SetReal", vr[i], NAMES, N_VR);
        a->s.r[vr[i]] = v[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    Arm *a = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_UNCERTAINTY) v[i] = a->s.uncertainty;
        else if (vr[i] == VR_SUBSTEPS) v[i] = a->s.substeps;
        else if (vr[i] == VR_DDQ_MODE) v[i] = a->s.ddq_mode;
        else return refuse_access(&a->host, "fmi2GetInteger", vr[i], NAMES, N_VR);
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    Arm *a = c;
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == VR_UNCERTAINTY) a->s.uncertainty = v[i];
        else if (vr[i] == VR_SUBSTEPS) a->s.substeps = v[i];
        else if (vr[i] == VR_DDQ_MODE) a->s.ddq_mode = v[i];
        else return refuse_access(&a->host, "fmi2SetInteger", vr[i], NAMES, N_VR);
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noSetPrior)
{
    Arm *a = c;
    (void)noSetPrior;
    if (!rk4(&a->s, t, h)) {
        char msg[160];
        snprintf(msg, sizeof msg, "state not finite after t = %.9g s", t + h);
        say(&a->host, fmi2Error, msg);
        return fmi2Error;
    }
    return fmi2OK;
}
