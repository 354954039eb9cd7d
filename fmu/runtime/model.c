/* rotor-inflow FMU: the finite-state inflow model (see model.h).  Equation references: docs/theory.md. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "linalg.h"

void set_tables(int k, SetTables *t)
{
    if (k == 0) {
        t->n = N_C; t->gamma = T_GAMMA_C; t->s = T_S_C;
        t->p1 = T_P1_C; t->p2 = T_P2_C; t->sign = T_SIGN_C; t->i01 = I01;
        t->d_sp = (Sparse){T_D_C_ROW, T_D_C_COL, T_D_C_VAL};
    } else {
        t->n = N_S; t->gamma = T_GAMMA_S; t->s = T_S_S;
        t->p1 = T_P1_S; t->p2 = T_P2_S; t->sign = T_SIGN_S; t->i01 = -1;
        t->d_sp = (Sparse){T_D_S_ROW, T_D_S_COL, T_D_S_VAL};
    }
}

/* ---------------------------------------------------------------------------------------------------------- */
/* mass flow and skew (docs/theory.md §2.6, 7.1-7.2); the same operations, in the same order, as FiniteStateModel      */
/* ---------------------------------------------------------------------------------------------------------- */

static Flow rotor_flow(double lambda_m, double mu, double lambda_f)
{
    Flow f;
    double normal = lambda_f + lambda_m;
    double v_t;
    mu = fabs(mu);
    v_t = hypot(mu, normal);
    f.clamped = 0;
    if (v_t < MIN_MASS_FLOW) { v_t = MIN_MASS_FLOW; f.clamped++; }
    f.v_t = v_t;
    f.v_m = (mu * mu + normal * (lambda_f + 2.0 * lambda_m)) / v_t;
    if (f.v_m < MIN_MASS_FLOW) { f.v_m = MIN_MASS_FLOW; f.clamped++; }
    f.skew = (mu > 0 || normal != 0) ? atan2(mu, fabs(normal)) : 0.0;
    f.x = tan(f.skew / 2.0);
    return f;
}

Flow model_rotor_flow(double lambda_m, double mu, double lambda_f) { return rotor_flow(lambda_m, mu, lambda_f); }

/* the mass-flow law of the vrs_model parameter (FixedStepCore.flow_for) */
static Flow flow_for(const ModelData *m, double lambda_m, double mu, double lambda_f)
{
    int law = (int)m->vrs_model;
    return law ? vrs_flow(lambda_m, mu, lambda_f, law) : rotor_flow(lambda_m, mu, lambda_f);
}

static void skew_parameter(double lambda_m, double mu, double lambda_f, double *x, double *dx)
{
    double n = lambda_f + lambda_m, r2, chi, dchi;
    mu = fabs(mu);
    r2 = mu * mu + n * n;
    if (r2 == 0.0) { *x = 0.0; *dx = 0.0; return; }
    chi = atan2(mu, fabs(n));
    *x = tan(chi / 2.0);
    dchi = -mu * copysign(1.0, n) / r2;
    *dx = 0.5 * (1.0 + *x * *x) * dchi;
}

void influence(const SetTables *t, double x, double *L, int derivative)
{
    double xp[MAX_POW + 1];
    int k, i, n2 = t->n * t->n;
    for (k = 0; k <= MAX_POW; k++) {
        if (!derivative) xp[k] = pow(x, (double)k);
        else xp[k] = k > 0 ? (double)k * pow(x, (double)(k - 1)) : 0.0;
    }
    for (i = 0; i < n2; i++) L[i] = (xp[t->p1[i]] + (double)t->sign[i] * xp[t->p2[i]]) * t->gamma[i];
}

/* ---------------------------------------------------------------------------------------------------------- */
/* loads, frames                                                                                                */
/* ---------------------------------------------------------------------------------------------------------- */
typedef struct { double omega_r, mu, lambda_f, beta, ct, c_roll, c_pitch; } Nondim;

static Nondim nondimensional(const ModelData *m, double beta_keep)
{
    Nondim d;
    double s = m->rotation_sense, fx = m->freestream[0], fy = s * m->freestream[1], q;
    double area = PI * m->radius * m->radius, roll, pitch, cb, sb;
    d.omega_r = m->rotor_speed * m->radius;
    q = hypot(fx, fy);
    d.mu = q / d.omega_r;
    d.lambda_f = m->freestream[2] / d.omega_r;
    d.beta = q > 0.0 ? atan2(-fy, -fx) : beta_keep;  /* azimuth of the upstream direction */
    d.ct = m->thrust / (m->air_density * area * d.omega_r * d.omega_r);
    roll = s * m->roll_moment / (m->air_density * area * m->radius * d.omega_r * d.omega_r);
    pitch = m->pitch_moment / (m->air_density * area * m->radius * d.omega_r * d.omega_r);
    cb = cos(d.beta); sb = sin(d.beta);
    d.c_roll = roll * cb + pitch * sb;    /* hub moments into the wind axes */
    d.c_pitch = -roll * sb + pitch * cb;
    return d;
}

/* the loads tau in the wind frame: those of thrust and moments, and the given ones (the tau input, the blade loads
 * and extra: N_TAU values in the tau input's order and frame, or NULL) turned from the rotor's azimuth into it */
static void loads(const ModelData *m, const Nondim *d, const double *extra, double *tau)
{
    double given[N_ALL], wind[N_ALL];
    int i;
    memset(tau, 0, sizeof(double) * N_ALL);
    tau[I01] = TAU_CT * d->ct;                              /* docs/theory.md §2.3: tau_1^0 = (sqrt3/4) C_T */
    if (I12C >= 0) tau[I12C] = TAU_MOMENT * (-d->c_pitch);   /* tau_2^1 = 1/2 sqrt(15/2) C_c, C_c = -C_M */
    if (I12S >= 0) tau[N_C + I12S] = TAU_MOMENT * (-d->c_roll);
    if (N_TAU == 0) return;
    /* the tau inputs: the rotor's own azimuth from the tail, hub-fixed (the model orientation), into the wind frame */
    memset(given, 0, sizeof(given));
    for (i = 0; i < N_TAU; i++) given[T_TAU_SLOT[i]] = m->tau_in[i];
    blade_tau(m, given);
    if (extra) for (i = 0; i < N_TAU; i++) given[T_TAU_SLOT[i]] += extra[i];
    rotate_states(given, wind, d->beta);
    for (i = 0; i < N_ALL; i++) tau[i] += wind[i];
}

/* rotate harmonic pairs by cos and sin of m delta per harmonic m: the same field seen from an azimuth origin moved
 * by delta (psi' = psi + delta) */
static void rotate_states_by(const double *in, double *out, const double *cm, const double *sm)
{
    int i;
    memcpy(out, in, sizeof(double) * N_ALL);
    for (i = 0; i < N_C; i++) {
        int j = T_PAIR_C[i];
        if (j >= 0) {
            double a = in[i], b = in[N_C + j], c = cm[T_M_C[i]], s = sm[T_M_C[i]];
            out[i] = a * c - b * s;
            out[N_C + j] = a * s + b * c;
        }
    }
}

static void harmonic_trig(double delta, double *cm, double *sm)
{
    int m;
    for (m = 0; m <= M_MAX; m++) { cm[m] = cos(m * delta); sm[m] = sin(m * delta); }
}

void rotate_states(const double *in, double *out, double delta)
{
    double cm[M_MAX + 1], sm[M_MAX + 1];   /* formed once per harmonic */
    harmonic_trig(delta, cm, sm);
    rotate_states_by(in, out, cm, sm);
}

/* ---------------------------------------------------------------------------------------------------------- */
/* steady state (FiniteStateModel.steady_rotor)                                                               */
/* ---------------------------------------------------------------------------------------------------------- */
static double g_momentum(double lam, double mu, double lf, double target)
{
    return lam * rotor_flow(lam, mu, lf).v_t - target;
}

static double bisect(double lo, double hi, double mu, double lf, double target)
{
    double flo = g_momentum(lo, mu, lf, target);
    int it;
    for (it = 0; it < 200; it++) {
        double mid = 0.5 * (lo + hi), fm = g_momentum(mid, mu, lf, target);
        if (fm == 0.0 || (hi - lo) < 1e-15 * fmax(1.0, fabs(mid))) return mid;
        if ((fm < 0) == (flo < 0)) { lo = mid; flo = fm; } else hi = mid;
    }
    return 0.5 * (lo + hi);
}

static double steady_lambda(double tau01, double mu, double lambda_f)
{
    double target = MEAN_INFLOW_GAIN * tau01, sign = target >= 0.0 ? 1.0 : -1.0;
    double lam_h = sqrt(fabs(target)), lf = sign * lambda_f, hi, prev_x, prev_g, best_max = -1.0, best_min = -1.0;
    int i, found = 0;
    if (target == 0.0) return 0.0;
    hi = fabs(lf) + 2.0 * lam_h + 1e-3;
    prev_x = 0.0;
    prev_g = g_momentum(0.0, mu, lf, fabs(target));
    for (i = 1; i <= 4000; i++) {
        double x = hi * (double)i / 4000.0, g = g_momentum(x, mu, lf, fabs(target));
        double sp = (prev_g > 0) - (prev_g < 0), sg = (g > 0) - (g < 0);
        if (sp * sg <= 0) {
            double r = bisect(prev_x, x, mu, lf, fabs(target));
            if (!found) best_min = r;
            best_max = r;
            found = 1;
        }
        prev_x = x; prev_g = g;
    }
    if (!found) return NAN;
    return sign * (lf >= -2.0 * lam_h ? best_max : best_min);
}

static void steady_states(const double *tau, const Flow *f, double *nh)
{
    int k, i;
    double L[N_MAX * N_MAX], w[N_MAX];
    for (k = 0; k < 2; k++) {
        SetTables t;
        set_tables(k, &t);
        if (t.n == 0) continue;
        influence(&t, f->x, L, 0);
        for (i = 0; i < t.n; i++) w[i] = tau[k * N_C + i] / (i == t.i01 ? f->v_t : f->v_m);
        matvec(t.n, L, w, nh + k * N_C);
    }
}

int model_check_inputs(const ModelData *m, char *msg, int len)
{
    size_t j;
    /* every input and parameter finite and within its range (the variable table: generate.variable_macros) */
#define CHECK(name, member, count, lo, hi)                                                                        \
    for (j = 0; j < (count); j++) {                                                                               \
        double v = (&m->member)[j];                                                                               \
        if (!isfinite(v) || v < (lo) || v > (hi)) {                                                               \
            char at[24] = "";                                                                                     \
            if ((count) > 1) snprintf(at, sizeof(at), "[%zu]", j);                                                \
            if (!isfinite(v)) snprintf(msg, len, "%s%s = %g is not finite", name, at, v);                         \
            else snprintf(msg, len, "%s%s = %g is outside [%g, %g]", name, at, v, (double)(lo), (double)(hi));    \
            return -1;                                                                                            \
        }                                                                                                         \
    }
    SETTABLE_VARIABLES(CHECK)
#undef CHECK
    if (m->rotor_speed <= 0) { snprintf(msg, len, "rotor_speed = %g rad/s must be > 0", m->rotor_speed); return -1; }
    if (m->air_density <= 0) { snprintf(msg, len, "air_density = %g kg/m3 must be > 0", m->air_density); return -1; }
    if (m->radius <= 0) { snprintf(msg, len, "radius = %g m must be > 0", m->radius); return -1; }
    if (m->rotation_sense != 1.0 && m->rotation_sense != -1.0) {
        snprintf(msg, len, "rotation_sense = %g must be +1 (counter-clockwise) or -1", m->rotation_sense);
        return -1;
    }
    if (m->vrs_model != 0.0 && m->vrs_model != 1.0 && m->vrs_model != 2.0) {
        snprintf(msg, len, "vrs_model = %g must be 0 (momentum theory), 1 (Johnson's baseline) or 2 (Johnson's "
                 "empirical curve, with the vortex-ring increment)", m->vrs_model);
        return -1;
    }
#if GROUND
    {
        GroundGeom g;
        if (ground_geometry(m, m->beta, &g, msg, len)) return -1;
    }
#endif
    if (N_PROBE > 0 && fabs(m->radius - BUILD_RADIUS) > 1e-12 * BUILD_RADIUS) {
        snprintf(msg, len, "radius = %.17g m differs from the build radius %.17g m the probe maps were made for",
                 m->radius, BUILD_RADIUS);
        return -1;
    }
    return 0;
}

void model_reset(ModelData *m)
{
    memset(m->nh, 0, sizeof(m->nh));
    m->lambda_m = m->lambda_prev = m->h_prev = 0.0;
    m->has_prev = 0;
    m->have_row = 0;
    m->row_x = 0.0;
    m->beta = 0.0;
    m->steps = 0;
    m->clamp_count = 0;
    m->hist_count = 0;
    m->since_sample = 0.0;
    m->l_cache_valid = 0;
    m->stage_valid = 0;
    m->stage_pending[0] = m->stage_pending[1] = 0;
    m->out_trig_valid = 0;
    memset(m->tau_hub, 0, sizeof(m->tau_hub));
#if GROUND
    m->lambda_g = m->lambda_g_prev = 0.0;
    m->has_g_prev = m->ground_on = 0;
    memset(m->ground_dg, 0, sizeof(m->ground_dg));
    m->ground_valid = 0;
#endif
}


/* the steady state with the ground's image and/or the VRS law (FiniteStateModel.steady_rotor_nh): lambda_g the fixed
 * point of lambda_g -> the image's mean of the steady state at lambda_f + lambda_g, by secant iterations */
static int steady_at(ModelData *m, const double *tau, const Nondim *d, const GroundGeom *g, double lam_g,
                     double *lam, Flow *f, double *mean, char *msg, int len)
{
    double lf = d->lambda_f + lam_g;
    int law = (int)m->vrs_model;
    if (law == 0) {
        *lam = steady_lambda(tau[I01], d->mu, lf);
        if (!isfinite(*lam)) { snprintf(msg, len, "no steady mean inflow for C_T = %g", d->ct); return -1; }
        *f = rotor_flow(*lam, d->mu, lf);
    } else {
        *lam = vrs_steady_mean_inflow(2.0 * MEAN_INFLOW_GAIN * tau[I01], d->mu, lf, law);
        *f = vrs_flow(*lam, d->mu, lf, law);
    }
    steady_states(tau, f, m->nh);
    *mean = 0.0;
#if GROUND
    if (g->active) *mean = ground_terms(m, g, m->nh, m->ground_dg);
#else
    (void)g;
#endif
    return 0;
}

static int steady_extended(ModelData *m, const double *tau, const Nondim *d, const GroundGeom *g, double *lam, Flow *f,
                           char *msg, int len)
{
    double x0 = 0.0, x1, f0, f1, mean;
    int it, done = 0;
    if (steady_at(m, tau, d, g, 0.0, lam, f, &mean, msg, len)) return -1;
    f0 = mean - x0;
    x1 = mean;
    for (it = 0; it < 100; it++) {
        double next;
        if (!g->active || f0 == 0.0) { done = 1; break; }
        if (steady_at(m, tau, d, g, x1, lam, f, &mean, msg, len)) return -1;
        f1 = mean - x1;
        /* 1e-14 of lambda_m: a few ulps of the image's mean */
        if (fabs(f1) <= 1e-14 * fmax(fabs(*lam), fabs(x1)) || f1 == f0) { x0 = x1; done = 1; break; }
        next = x1 - f1 * (x1 - x0) / (f1 - f0);
        x0 = x1; x1 = next; f0 = f1;
    }
    if (!done || !isfinite(x0)) {
        snprintf(msg, len, "no steady ground inflow found (mu = %g, lambda_f = %g)", d->mu, d->lambda_f);
        return -1;
    }
    f->clamped += g->clamped;
    m->clamp_count = f->clamped;   /* as FixedStepCore.initialize_steady's extended state */
#if GROUND
    m->ground_on = g->active;
    m->lambda_g = mean;
    if (!g->active) memset(m->ground_dg, 0, sizeof(m->ground_dg));
#endif
    return 0;
}

int model_initialize(ModelData *m, char *msg, int len) { return model_initialize_loads(m, NULL, msg, len); }

int model_initialize_loads(ModelData *m, const double *extra, char *msg, int len)
{
    double tau[N_ALL];
    Nondim d;
    Flow f;
    double lam;
    GroundGeom g;
    if (model_check_inputs(m, msg, len)) return -1;
    if (blade_prepare(m, msg, len)) return -1;
    model_reset(m);
    d = nondimensional(m, 0.0);
    loads(m, &d, extra, tau);
    g.active = g.clamped = 0;
#if GROUND
    if (ground_geometry(m, d.beta, &g, msg, len)) return -1;
#endif
    if (g.active || m->vrs_model != 0.0) {
        if (steady_extended(m, tau, &d, &g, &lam, &f, msg, len)) return -1;
    } else {
        lam = steady_lambda(tau[I01], d.mu, d.lambda_f);
        if (!isfinite(lam)) { snprintf(msg, len, "no steady mean inflow for C_T = %g", d.ct); return -1; }
        f = rotor_flow(lam, d.mu, d.lambda_f);
        steady_states(tau, &f, m->nh);
    }
    if (!isfinite(f.v_t) || !isfinite(f.v_m) || !isfinite(d.mu) || !isfinite(d.lambda_f) || !isfinite(d.ct)) {
        snprintf(msg, len, "the inputs overflow the non-dimensional state (mu = %g, lambda_f = %g, C_T = %g)", d.mu,
                 d.lambda_f, d.ct);
        return -1;
    }
    {
        int i;
        for (i = 0; i < N_ALL; i++) if (!isfinite(m->nh[i])) { snprintf(msg, len, "the steady state is not finite (C_T = %g)", d.ct); return -1; }
    }
    m->lambda_m = lam;
    m->beta = d.beta;
    m->skew = f.skew; m->skew_x = f.x; m->v_t = f.v_t; m->v_m = f.v_m; m->mu = d.mu; m->lambda_f = d.lambda_f;
    rotate_states(tau, m->tau_hub, -m->beta);
    wake_fill(m);
    model_outputs(m);
    return 0;
}

static int same_key(const double *a, const double *b)
{
    return a[0] == b[0] && a[1] == b[1] && a[2] == b[2] && a[3] == b[3];
}

/* the coefficients (X, V_T, V_m, h) moved by more than STAGE_MAX_CHANGE since the factorisation (stepper._moved) */
static int moved(const double *key0, const double *key)
{
    int i;
    if (fabs(key[0] - key0[0]) > STAGE_MAX_CHANGE) return 1;
    for (i = 1; i < 4; i++) if (fabs(key[i] - key0[i]) > STAGE_MAX_CHANGE * fabs(key0[i])) return 1;
    return 0;
}

/* one internal step of length h = Omega dt in rotor time (inflow_core.stepper.FixedStepCore.step) */
static int core_step(ModelData *m, const double *tau, double mu, double lf, double h, const GroundGeom *g, char *msg,
                     int len)
{
    double lam_mid, new_lambda, next_nh[N_ALL], key[4], dx, lf_flow = lf, lf_mean = lf;
#if GROUND
    double lam_g0 = 0.0, lam_g_new = 0.0, dg_new[N_ALL];
#endif
    double l_cos[N_C * N_C];   /* the cosine set's L(X), when this step forms it (a refresh) */
    int piv[N_MAX], k, i, j, exact, have_l_cos = 0;
    Flow f;
    if (!m->has_prev || m->h_prev <= 0.0) lam_mid = m->lambda_m;
    else lam_mid = m->lambda_m + 0.5 * (h / m->h_prev) * (m->lambda_m - m->lambda_prev);
#if GROUND
    if (g->active) {   /* the image's mean of this state under this step's ground, extrapolated like lambda_m */
        double lam_g_mid;
        lam_g0 = ground_mean(m, g, m->nh);
        lam_g_mid = lam_g0;
        if (m->has_g_prev && m->h_prev > 0.0) lam_g_mid += 0.5 * (h / m->h_prev) * (m->lambda_g - m->lambda_g_prev);
        lf_flow = lf + lam_g_mid;   /* docs/theory.md §7.5: the image's mean joins the normal flow */
    }
#endif
    f = flow_for(m, lam_mid, mu, lf_flow);
    if (!isfinite(f.v_t) || !isfinite(f.v_m) || !isfinite(f.x)) {
        snprintf(msg, len, "the mass flow overflows (mu = %g, lambda_f = %g)", mu, lf);
        return -1;
    }
    key[0] = f.x; key[1] = f.v_t; key[2] = f.v_m; key[3] = h;
    /* refreshed as in FixedStepCore.step: every STAGE_REFRESH steps or on a coefficient move, unless unchanged */
    if (!m->stage_valid || (!same_key(m->stage_key, key) && (m->steps % STAGE_REFRESH == 0 || moved(m->stage_key, key)))) {
        if (factorise(m, &f, h, key, l_cos, msg, len)) return -1;
        have_l_cos = 1;
    } else make_pending_tables(m);
    exact = same_key(m->stage_key, key);
    dx = m->stage_key[0] - f.x;
    for (k = 0; k < 2; k++) {   /* one set after the other: each one's tables stay in cache for its two stages */
        SetTables t;
        set_tables(k, &t);
        if (t.n > 0) advance_set(m, k, &t, tau + k * N_C, &f, h, dx, exact, next_nh + k * N_C);
    }
#if GROUND
    if (g->active) {   /* the new state's image, and the normal flow its own lambda_m is consistent with */
        lam_g_new = ground_terms(m, g, next_nh, dg_new);
        lf_mean = lf + lam_g_new;
    }
#endif
    /* lambda_m = G [L_oo(X)^-1 (M_NH alpha_c)_odd]_(0,1) at the new state's own skew (FiniteStateModel.mean_inflow,
     * FixedStepCore._mean_inflow): the row q = e0^T L_oo^-1 and dq/dX are refreshed every CONSISTENCY_REFRESH
     * steps, or sooner when X has moved by more than CONSISTENCY_MAX_DX, and extrapolated linearly in X in
     * between; two Newton steps on lambda = G q(X(lambda)) g */
    {
        double g[N_CO], a = 0.0, b = 0.0, lam;
        int it;
        SetTables t;
        set_tables(0, &t);
        if (!m->have_row || m->steps % CONSISTENCY_REFRESH == 0 || fabs(f.x - m->row_x) > CONSISTENCY_MAX_DX) {
            double loo[N_CO * N_CO], dL[N_C * N_C], tq[N_CO];
            if (!have_l_cos) influence(&t, f.x, l_cos, 0);   /* L(X) of the cosine set; its odd block */
            for (i = 0; i < N_CO; i++) for (j = 0; j < N_CO; j++) loo[i * N_CO + j] = l_cos[i * N_C + j];
            if (lu_factor(N_CO, loo, piv)) {
                snprintf(msg, len, "odd influence block singular at X = %g", f.x);
                return -1;
            }
            memset(m->row, 0, sizeof(m->row));
            m->row[I01] = 1.0;
            lu_solve_transposed(N_CO, loo, piv, m->row);
            influence(&t, f.x, dL, 1);
            for (j = 0; j < N_CO; j++) {
                double s = 0.0;
                for (i = 0; i < N_CO; i++) s += m->row[i] * dL[i * N_C + j];
                tq[j] = s;
            }
            lu_solve_transposed(N_CO, loo, piv, tq);
            for (j = 0; j < N_CO; j++) m->drow[j] = -tq[j];
            m->row_x = f.x;
            m->have_row = 1;
        }
        for (i = 0; i < N_CO; i++) g[i] = next_nh[i];   /* (M_NH alpha_c)_odd */
        for (i = 0; i < N_CO; i++) { a += m->row[i] * g[i]; b += m->drow[i] * g[i]; }
        lam = MEAN_INFLOW_GAIN * (a + (f.x - m->row_x) * b);
        for (it = 0; it < 2; it++) {
            double x, dx, res;
            skew_parameter(lam, mu, lf_mean, &x, &dx);
            res = lam - MEAN_INFLOW_GAIN * (a + (x - m->row_x) * b);
            lam -= res / (1.0 - MEAN_INFLOW_GAIN * b * dx);
        }
        new_lambda = lam;
    }
    for (i = 0; i < N_ALL; i++) if (!isfinite(next_nh[i])) { snprintf(msg, len, "the step produced non-finite states"); return -1; }
    if (!isfinite(new_lambda)) { snprintf(msg, len, "the step produced a non-finite mean inflow"); return -1; }
    memcpy(m->nh, next_nh, sizeof(next_nh));
    m->lambda_prev = m->lambda_m;
    m->lambda_m = new_lambda;
    m->has_prev = 1;
    m->h_prev = h;
    m->steps++;
    m->clamp_count += f.clamped + g->clamped;
#if GROUND
    m->ground_on = g->active;
    m->has_g_prev = g->active;
    m->lambda_g = lam_g_new;
    m->lambda_g_prev = lam_g0;
    if (g->active) memcpy(m->ground_dg, dg_new, sizeof(dg_new));
    else memset(m->ground_dg, 0, sizeof(m->ground_dg));
#endif
    m->skew = f.skew; m->skew_x = f.x; m->v_t = f.v_t; m->v_m = f.v_m;
    return 0;
}

/* a wake sample whose time falls within this of a step's end is taken at the end (the sums of equal steps round) */
#define SAMPLE_SNAP (1e-9 * WAKE_SAMPLE_S)

int model_step(ModelData *m, double dt, char *msg, int len) { return model_step_loads(m, dt, NULL, msg, len); }

int model_step_loads(ModelData *m, double dt, const double *extra, char *msg, int len)
{
    double tau[N_ALL], rotated[N_ALL], before_x[N_ALL], before_tau[N_ALL];
    int sample_inside = 0;
    Nondim d;
    GroundGeom g;
    if (model_check_inputs(m, msg, len)) return -1;
    if (N_WAKE > 0 && m->since_sample + dt - WAKE_SAMPLE_S > SAMPLE_SNAP) {
        /* the next wake sample falls inside this step: keep its start, to interpolate at the sample's time */
        sample_inside = 1;
        wake_hub_states(m, before_x);
        memcpy(before_tau, m->tau_hub, sizeof(before_tau));
    }
    d = nondimensional(m, m->beta);
    if (!isfinite(d.mu) || !isfinite(d.lambda_f) || !isfinite(d.ct) || !isfinite(d.c_roll) || !isfinite(d.c_pitch)) {
        snprintf(msg, len, "the inputs overflow the non-dimensional state (mu = %g, lambda_f = %g, C_T = %g)", d.mu,
                 d.lambda_f, d.ct);
        return -1;
    }
    if (d.beta != m->beta) {  /* the wind turned: express the states in the new wind frame */
        rotate_states(m->nh, rotated, d.beta - m->beta);   /* M_NH is block diagonal per m: it commutes */
        memcpy(m->nh, rotated, sizeof(rotated));
        m->beta = d.beta;
    }
    loads(m, &d, extra, tau);
    m->mu = d.mu; m->lambda_f = d.lambda_f;
    g.active = g.clamped = 0;
#if GROUND
    if (ground_geometry(m, m->beta, &g, msg, len)) return -1;
#endif
    if (core_step(m, tau, d.mu, d.lambda_f, m->rotor_speed * dt, &g, msg, len)) return -1;
    if (N_WAKE > 0) {   /* the loads in hub axes: the wake's adjoint terms; a sample every WAKE_SAMPLE_S */
        double after_x[N_ALL], excess;
        int i;
        rotate_states(tau, m->tau_hub, -m->beta);
        m->since_sample += dt;
        excess = m->since_sample - WAKE_SAMPLE_S;
        if (excess >= -SAMPLE_SNAP) {
            wake_hub_states(m, after_x);
            if (sample_inside) {   /* linear in time within the step: the sample is `excess` before its end */
                double f = excess / dt;
                for (i = 0; i < N_ALL; i++) {
                    after_x[i] = (1.0 - f) * after_x[i] + f * before_x[i];
                    before_tau[i] = (1.0 - f) * m->tau_hub[i] + f * before_tau[i];
                }
                wake_push(m, after_x, before_tau);
                m->since_sample = excess;
            } else {
                wake_push(m, after_x, m->tau_hub);
                m->since_sample = 0.0;
            }
        }
    }
    return 0;
}

/* the MD weight of the blend at a point of hub position (x, y) and eta (outputs.FieldMap.md_weight_at, docs/theory.md §4.5) */
double md_weight(const ModelData *m, double x, double y, double eta, double sin_chi, double cb, double sb)
{
    double xm = x, ym = m->rotation_sense * y;
    double xw = xm * cb + ym * sb, yw = -xm * sb + ym * cb;
    double rho_b2 = xw <= 0.0 ? yw * yw : xw * xw + yw * yw;
    double d_b = fabs(yw) <= 1.0 ? 1.0 + eta * eta : 1.0 + eta * eta + BLEND_OUTBOARD * (yw * yw - 1.0);
    double b = BLEND_GAIN * (1.0 - rho_b2 * sin_chi / d_b), hh = fmax(eta - BLEND_EPS, 0.0);
    double bh = fmax(b, 0.0) * hh;
    return bh / (1.0 + bh);
}


/* the output maps (generate.tables) applied to the hub-frame M_NH alpha: NH w at every output point, then MD w, u
 * and v at the field probes */
LANE_CLONES
static void output_maps(const double *hub_nh, double *lam, double *field)
{
    colsum(N_ALL, MAP_NH_W, MAP_NH_W, T_MAP_NH, hub_nh, lam);
    if (N_FIELD > 0) colsum(N_ALL, MAP_FIELD_W, MAP_FIELD_W, T_MAP_FIELD, hub_nh, field);
}

void model_outputs(ModelData *m)
{
    double hub_nh[N_ALL], lam[MAP_NH_W], field[MAP_FIELD_W], lam_scale = m->rotor_speed * m->radius;
    double sin_chi = sin(m->skew), cb = cos(m->beta), sb = sin(m->beta);
#if GROUND
    double dg_hub[N_ALL];
#endif
    int i;
    if (!m->out_trig_valid || m->out_trig_beta != m->beta) {   /* cos, sin of -m beta: the wind turns rarely */
        harmonic_trig(-m->beta, m->out_cm, m->out_sm);
        m->out_trig_beta = m->beta;
        m->out_trig_valid = 1;
    }
    rotate_states_by(m->nh, hub_nh, m->out_cm, m->out_sm);   /* M_NH alpha, wind frame -> hub frame (model orientation) */
    /* Pitt-Peters coefficients in the rotor's own azimuth, hub-fixed (Model.pitt_peters_inflow): M_NH alpha */
    m->lambda_0 = sqrt(3.0) * hub_nh[I01];
    m->lambda_1c = I12C >= 0 ? sqrt(7.5) * hub_nh[I12C] : 0.0;
    m->lambda_1s = N_S > 0 && I12S >= 0 ? sqrt(7.5) * hub_nh[N_C + I12S] : 0.0;
#if GROUND
    if (m->ground_on) {   /* plus the image's Galerkin coefficients (docs/theory.md §7.5) */
        rotate_states_by(m->ground_dg, dg_hub, m->out_cm, m->out_sm);
        m->lambda_0 = sqrt(3.0) * (hub_nh[I01] + dg_hub[I01]);
        if (I12C >= 0) m->lambda_1c = sqrt(7.5) * (hub_nh[I12C] + dg_hub[I12C]);
        if (N_S > 0 && I12S >= 0) m->lambda_1s = sqrt(7.5) * (hub_nh[N_C + I12S] + dg_hub[N_C + I12S]);
    }
#endif
    if (m->rotation_sense < 0)   /* mirror y */
        for (i = 0; i < N_S; i++) hub_nh[N_C + i] = -hub_nh[N_C + i];
    /* the field maps times M_NH^-1, applied to M_NH alpha (1e3 times less rounding than through alpha for (12, 8)),
     * stored by state (generate.tables): NH w at every output point; MD w, u and v at the field probes.  The disk
     * grid is on the disk (eta = 0), where the MD weight is 0 (docs/theory.md §4.5): NH w alone */
    output_maps(hub_nh, lam, field);
#if GROUND
    if (m->ground_on) {   /* the image on the disk as its tabulated odd shapes (ground_tables.ground_grid) */
        int r;
        if (m->rotation_sense < 0) for (i = 0; i < N_S; i++) dg_hub[N_C + i] = -dg_hub[N_C + i];
        for (r = 0; r < G_RC + G_RS; r++) {
            double c = dg_hub[T_GROUND_SLOT[r]];
            for (i = 0; i < N_GRID; i++) lam[i] += c * T_GROUND_GRID[r * N_GRID + i];
        }
    }
#endif
    for (i = 0; i < N_GRID; i++) m->disk_w[i] = lam[i] * lam_scale;
    for (i = 0; i < N_FIELD; i++) {
        int o = N_GRID + i, p = T_PROBE_SLOT[i];
        double wmd = md_weight(m, T_OUT_X[o], T_OUT_Y[o], T_OUT_ETA[o], sin_chi, cb, sb), w = lam[o];
        if (wmd != 0.0) w += wmd * (field[i] - w);
        m->probe_uvw[3 * p] = field[N_FIELD + i] * lam_scale;
        m->probe_uvw[3 * p + 1] = field[2 * N_FIELD + i] * lam_scale;
        m->probe_uvw[3 * p + 2] = w * lam_scale;
    }
#if N_WAKE > 0
    wake_outputs(m, hub_nh, lam_scale);
#endif
}

void model_defaults(ModelData *m)
{
    size_t j;
#define START(vr, member, count, writable, offset) \
    if ((offset) >= 0) for (j = 0; j < (count); j++) (&m->member)[j] = T_START[(offset) + j];
    MODEL_VARIABLES(START)
#undef START
}

double *model_variable(ModelData *m, unsigned vr, int scalar_arrays, size_t *count, int *writable)
{
    /* an array is one reference (FMI 3) or one per element from its first (FMI 2: scalar_arrays) */
#define FIND(ref, member, n, w, offset)                                                    \
    if (vr == (ref) && (n == 1 || !scalar_arrays)) { *count = n; *writable = w; return &m->member; } \
    if (scalar_arrays && n > 1 && vr >= (ref) && vr < (ref) + (unsigned)(n)) {            \
        *count = 1; *writable = w; return &m->member + (vr - (ref));                      \
    }
    MODEL_VARIABLES(FIND)
#undef FIND
    /* the constant outputs: read-only tables */
#define FIND_CONST(ref, table, n)                                                          \
    if (vr == (ref) && !scalar_arrays) { *count = n; *writable = 0; return (double *)table; } \
    if (scalar_arrays && vr >= (ref) && vr < (ref) + (unsigned)(n)) {                     \
        *count = 1; *writable = 0; return (double *)table + (vr - (ref));                 \
    }
    CONSTANT_VARIABLES(FIND_CONST)
#undef FIND_CONST
    return NULL;
}
