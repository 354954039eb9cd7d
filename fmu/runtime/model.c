/* rotor-inflow FMU: the finite-state inflow model (see model.h).  Equation references: THEORY.md of the project. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model_internal.h"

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
/* mass flow and skew (THEORY 2.6, 7.1-7.2); the same operations, in the same order, as FiniteStateModel      */
/* ---------------------------------------------------------------------------------------------------------- */
typedef struct { double v_t, v_m, skew, x; int clamped; } Flow;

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

/* ---------------------------------------------------------------------------------------------------------- */
/* linear algebra                                                                                               */
/* ---------------------------------------------------------------------------------------------------------- */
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

/* the dot product of a row and a vector with four partial sums (the triangular solves' inner loops: one serial
 * sum would wait on the latency of every addition) */
static double dot4(int n, const double *a, const double *x)
{
    double s0 = 0.0, s1 = 0.0, s2 = 0.0, s3 = 0.0;
    int j = 0;
    for (; j + 4 <= n; j += 4) {
        s0 += a[j] * x[j];
        s1 += a[j + 1] * x[j + 1];
        s2 += a[j + 2] * x[j + 2];
        s3 += a[j + 3] * x[j + 3];
    }
    for (; j < n; j++) s0 += a[j] * x[j];
    return (s0 + s1) + (s2 + s3);
}

void matvec(int n, const double *a, const double *x, double *y)
{
    int i;
    for (i = 0; i < n; i++) y[i] = dot4(n, a + (size_t)i * n, x);
}

void spmv(int n, const Sparse *a, const double *x, double *y)
{
    int i, k;
    for (i = 0; i < n; i++) {
        double s = 0.0;
        for (k = a->row[i]; k < a->row[i + 1]; k++) s += a->val[k] * x[a->col[k]];
        y[i] = s;
    }
}

#if defined(__GNUC__) && !defined(__clang__) && defined(__x86_64__) && defined(__linux__) && !defined(ROTOR_INFLOW_NO_CLONES)
/* the kernels below compiled for AVX-512, AVX2 and the x86-64 baseline, the variant chosen at load time (ifunc).
 * Each lane keeps its own sums and no multiply-add is fused (-ffp-contract=off, build.CFLAGS), so every variant
 * gives the same bits, only faster (test_fmu: a baseline-only build, ROTOR_INFLOW_NO_CLONES, is bit-identical) */
#define LANE_CLONES __attribute__((target_clones("avx512f", "avx2", "default")))
#define LANE_INLINE __attribute__((always_inline)) inline   /* into each clone, compiled for its target */
#else
#define LANE_CLONES
#define LANE_INLINE inline
#endif

/* y = x^T Z over the first width columns of rows at the given stride: y[i] = sum_j Z[j][i] x[j], j in order (one
 * chain per column, the columns in vector lanes).  The stage products and the output maps stream their tables from
 * the L2 cache: the step's cost is their bytes, so each row is read once, whole.  Inlined where the sizes are
 * compile-time constants, so that the sums stay in vector registers (70 GB/s here against 58 in memory) */
#define MAX2(a, b) ((a) > (b) ? (a) : (b))
#define COLSUM_MAX MAX2(MAX2(K_STRIDE(N_MAX), MAP_NH_W), MAP_FIELD_W)
static LANE_INLINE void colsum(int rows, int width, int stride, const double *restrict z, const double *restrict x,
                               double *restrict y)
{
    double acc[COLSUM_MAX];
    int i, j;
    for (i = 0; i < width; i++) acc[i] = 0.0;
    for (j = 0; j < rows; j++) {
        const double *restrict zj = z + (size_t)j * stride;
        double xj = x[j];
        for (i = 0; i < width; i++) acc[i] += zj[i] * xj;
    }
    for (i = 0; i < width; i++) y[i] = acc[i];
}

/* colsum with sizes known only at run time (the LU path: two steps in STAGE_REFRESH at most) */
static void colsum_rt(int rows, int width, int stride, const double *z, const double *x, double *y)
{
    colsum(rows, width, stride, z, x, y);
}

/* solve A^T X = B in place (B: n rows of width entries at stride width) from the LU of A (P A = L U, lu_factor):
 * A^T = U^T L^T P, so X = P^T L^-T U^-T B (LAPACK dgetrs, trans), whole rows at a time: every column is one
 * backward-stable substitution.  Inlined with constant sizes (stage_tables_cos, _sin): a row then stays in vector
 * registers over its whole substitution, and the rows it subtracts stream from the L1 cache */
#define SOLVE_MAX PAD8(N_MAX + 1)
static LANE_INLINE void lu_solve_transposed_rows(int n, int width, const double *restrict lu,
                                                 const int *restrict piv, double *restrict b)
{
    int i, j, k;
    for (i = 0; i < n; i++) {   /* U^T Y = B */
        double acc[SOLVE_MAX], d = lu[i * n + i];
        for (j = 0; j < width; j++) acc[j] = b[(size_t)i * width + j];
        for (k = 0; k < i; k++) {
            const double *restrict rk = b + (size_t)k * width;
            double u = lu[k * n + i];
            for (j = 0; j < width; j++) acc[j] -= u * rk[j];
        }
        for (j = 0; j < width; j++) b[(size_t)i * width + j] = acc[j] / d;
    }
    for (i = n - 1; i >= 0; i--) {   /* L^T Y2 = Y (unit diagonal) */
        double acc[SOLVE_MAX];
        for (j = 0; j < width; j++) acc[j] = b[(size_t)i * width + j];
        for (k = i + 1; k < n; k++) {
            const double *restrict rk = b + (size_t)k * width;
            double l = lu[k * n + i];
            for (j = 0; j < width; j++) acc[j] -= l * rk[j];
        }
        for (j = 0; j < width; j++) b[(size_t)i * width + j] = acc[j];
    }
    for (k = n - 1; k >= 0; k--)   /* P^T: the row swaps undone in reverse order */
        if (piv[k] != k) {
            double *ra = b + (size_t)k * width, *rb = b + (size_t)piv[k] * width;
            for (j = 0; j < width; j++) { double t = ra[j]; ra[j] = rb[j]; rb[j] = t; }
        }
}

/* stage_k and stage_p of each set from the LU of its stage matrix and the right-hand sides they hold */
LANE_CLONES
static void stage_tables_cos(const double *lu, const int *piv, double *kt, double *pt)
{
    lu_solve_transposed_rows(N_C, K_STRIDE(N_C), lu, piv, kt);
    lu_solve_transposed_rows(N_C, P_STRIDE(N_C), lu, piv, pt);
}

LANE_CLONES
static void stage_tables_sin(const double *lu, const int *piv, double *kt, double *pt)
{
    lu_solve_transposed_rows(N_S, K_STRIDE(N_S), lu, piv, kt);
    lu_solve_transposed_rows(N_S, P_STRIDE(N_S), lu, piv, pt);
}

/* LU with partial pivoting, row major, in place; returns 0 or the 1-based index of a zero pivot.
 * Right-looking in panels of LU_NB columns: the trailing rows get the panel's LU_NB rank-1 updates in one pass
 * (each element is loaded and stored once per panel instead of once per column), applied one after the other,
 * so every element sees the same operations in the same order as the unblocked algorithm: the factors are the
 * same to the bit.  The trailing pass is what memory bandwidth limited (n = 74 fills the L1 cache). */
#define LU_NB 4
LANE_CLONES
static int lu_factor(int n, double *a, int *piv)
{
    int kb, i, j, k;
    for (kb = 0; kb < n; kb += LU_NB) {
        int ke = kb + LU_NB < n ? kb + LU_NB : n;
        for (k = kb; k < ke; k++) {   /* the panel: columns kb..ke-1 of rows k..n-1 */
            int p = k;
            double best = fabs(a[k * n + k]);
            for (i = k + 1; i < n; i++) if (fabs(a[i * n + k]) > best) { best = fabs(a[i * n + k]); p = i; }
            piv[k] = p;
            if (best == 0.0) return k + 1;
            if (p != k) for (j = 0; j < n; j++) { double tmp = a[k * n + j]; a[k * n + j] = a[p * n + j]; a[p * n + j] = tmp; }
            for (i = k + 1; i < n; i++) {
                double *restrict ri = a + i * n;           /* rows i and k never overlap (i > k) */
                const double *restrict rk = a + k * n;
                double l = ri[k] / rk[k];
                ri[k] = l;
                for (j = k + 1; j < ke; j++) ri[j] -= l * rk[j];
            }
        }
        /* columns ke..n-1 have seen none of the panel's updates yet (so the row swaps above moved them
         * consistently): the panel's rows first (U12, in order), then the trailing rows */
        for (i = kb + 1; i < ke; i++) {
            double *restrict ri = a + i * n;
            for (k = kb; k < i; k++) {
                const double *restrict rk = a + k * n;
                double l = ri[k];
                for (j = ke; j < n; j++) ri[j] -= l * rk[j];
            }
        }
        for (i = ke; i < n; i++) {
            double *restrict ri = a + i * n;
            if (ke - kb == 4) {
                const double *restrict r0 = a + kb * n, *restrict r1 = r0 + n, *restrict r2 = r1 + n, *restrict r3 = r2 + n;
                double l0 = ri[kb], l1 = ri[kb + 1], l2 = ri[kb + 2], l3 = ri[kb + 3];
                for (j = ke; j < n; j++) {
                    double x = ri[j];
                    x -= l0 * r0[j];
                    x -= l1 * r1[j];
                    x -= l2 * r2[j];
                    x -= l3 * r3[j];
                    ri[j] = x;
                }
            } else {
                for (k = kb; k < ke; k++) {
                    const double *restrict rk = a + k * n;
                    double l = ri[k];
                    for (j = ke; j < n; j++) ri[j] -= l * rk[j];
                }
            }
        }
    }
    return 0;
}

/* solve A x = b in place from the LU of A (P A = L U, row major): the stage solves of a set whose tables are not
 * made yet (stage_pending), as numpy solves every stage */
static void lu_solve(int n, const double *lu, const int *piv, double *b)
{
    int i;
    for (i = 0; i < n; i++) if (piv[i] != i) { double t = b[i]; b[i] = b[piv[i]]; b[piv[i]] = t; }
    for (i = 0; i < n; i++) b[i] -= dot4(i, lu + (size_t)i * n, b);   /* L y = P b, unit diagonal */
    for (i = n - 1; i >= 0; i--) b[i] = (b[i] - dot4(n - 1 - i, lu + (size_t)i * n + i + 1, b + i + 1)) / lu[(size_t)i * n + i];
}

/* solve A^T y = b from the LU of A */
static void lu_solve_transposed(int n, const double *lu, const int *piv, double *b)
{
    int i, j;
    for (i = 0; i < n; i++) {  /* U^T z = b */
        for (j = 0; j < i; j++) b[i] -= lu[j * n + i] * b[j];
        b[i] /= lu[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) for (j = i + 1; j < n; j++) b[i] -= lu[j * n + i] * b[j];  /* L^T */
    for (i = n - 1; i >= 0; i--) if (piv[i] != i) { double t = b[i]; b[i] = b[piv[i]]; b[piv[i]] = t; }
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

static void loads(const ModelData *m, const Nondim *d, double *tau)
{
    double given[N_ALL], wind[N_ALL];
    int i;
    memset(tau, 0, sizeof(double) * N_ALL);
    tau[I01] = TAU_CT * d->ct;                              /* THEORY 2.3: tau_1^0 = (sqrt3/4) C_T */
    if (I12C >= 0) tau[I12C] = TAU_MOMENT * (-d->c_pitch);   /* tau_2^1 = 1/2 sqrt(15/2) C_c, C_c = -C_M */
    if (I12S >= 0) tau[N_C + I12S] = TAU_MOMENT * (-d->c_roll);
    if (N_TAU == 0) return;
    /* the tau inputs: the rotor's own azimuth from the tail, hub-fixed (the model orientation), into the wind frame */
    memset(given, 0, sizeof(given));
    for (i = 0; i < N_TAU; i++) given[T_TAU_SLOT[i]] = m->tau_in[i];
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
    const char *names[] = {"rotor_speed", "air_density", "freestream_x", "freestream_y", "freestream_z", "thrust",
                           "roll_moment", "pitch_moment", "radius"};
    double vals[9];
    int i;
    vals[0] = m->rotor_speed; vals[1] = m->air_density; vals[2] = m->freestream[0]; vals[3] = m->freestream[1];
    vals[4] = m->freestream[2]; vals[5] = m->thrust; vals[6] = m->roll_moment; vals[7] = m->pitch_moment;
    vals[8] = m->radius;
    for (i = 0; i < 9; i++) {
        if (!isfinite(vals[i])) { snprintf(msg, len, "%s = %g is not finite", names[i], vals[i]); return -1; }
    }
    for (i = 0; i < N_TAU; i++) {
        if (!isfinite(m->tau_in[i])) { snprintf(msg, len, "tau[%d] = %g is not finite", i, m->tau_in[i]); return -1; }
        if (fabs(m->tau_in[i]) > 1e3) {  /* loads over rho pi R^2 (Omega R)^2: 1e3 is 10^5 times a rotor's C_T */
            snprintf(msg, len, "tau[%d] = %g is outside [-1e3, 1e3]", i, m->tau_in[i]);
            return -1;
        }
    }
    if (m->rotor_speed <= 0) { snprintf(msg, len, "rotor_speed = %g rad/s must be > 0", m->rotor_speed); return -1; }
    if (m->air_density <= 0) { snprintf(msg, len, "air_density = %g kg/m3 must be > 0", m->air_density); return -1; }
    if (m->radius <= 0) { snprintf(msg, len, "radius = %g m must be > 0", m->radius); return -1; }
    if (m->rotation_sense != 1.0 && m->rotation_sense != -1.0) {
        snprintf(msg, len, "rotation_sense = %g must be +1 (counter-clockwise) or -1", m->rotation_sense);
        return -1;
    }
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
    m->l_cache_valid = 0;
    m->stage_valid = 0;
    m->stage_pending[0] = m->stage_pending[1] = 0;
    m->out_trig_valid = 0;
    memset(m->tau_hub, 0, sizeof(m->tau_hub));
}


int model_initialize(ModelData *m, char *msg, int len)
{
    double tau[N_ALL];
    Nondim d;
    Flow f;
    double lam;
    if (model_check_inputs(m, msg, len)) return -1;
    model_reset(m);
    d = nondimensional(m, 0.0);
    loads(m, &d, tau);
    lam = steady_lambda(tau[I01], d.mu, d.lambda_f);
    if (!isfinite(lam)) { snprintf(msg, len, "no steady mean inflow for C_T = %g", d.ct); return -1; }
    f = rotor_flow(lam, d.mu, d.lambda_f);
    if (!isfinite(f.v_t) || !isfinite(f.v_m) || !isfinite(d.mu) || !isfinite(d.lambda_f) || !isfinite(d.ct)) {
        snprintf(msg, len, "the inputs overflow the non-dimensional state (mu = %g, lambda_f = %g, C_T = %g)", d.mu,
                 d.lambda_f, d.ct);
        return -1;
    }
    steady_states(tau, &f, m->nh);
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

/* stage_apply through the LU of A0 (stage_lu), while the set's tables are pending: W0 = A0^-1 r by substitution,
 * W = W0 + A0^-1 e with e = dx L'(X0) W0 + D (dghv o W0), q = D (v o W).  stage_p holds L'(X0)^T by rows until its
 * solve (the right-hand side it is made from), so L'(X0) W0 is the same column sum as P r */
static void stage_apply_lu(const ModelData *m, int k, int n, double dx, double dg_m, double dg_t, double v_m,
                           double v_t, const double *d, int exact, const double *r, double *q)
{
    double w[P_STRIDE(N_MAX)], e[N_MAX], lp[P_STRIDE(N_MAX)];
    int i, i01;
    SetTables t;
    set_tables(k, &t);
    i01 = t.i01;
    for (i = 0; i < n; i++) w[i] = r[i];
    for (i = n; i < P_STRIDE(N_MAX); i++) w[i] = 0.0;
    lu_solve(n, m->stage_lu[k], m->stage_piv[k], w);
    if (!exact) {
        double dw[N_MAX];
        for (i = 0; i < n; i++) dw[i] = (i == i01 ? dg_t : dg_m) * w[i];
        spmv(n, &t.d_sp, dw, e);
        if (dx != 0.0) {
            colsum_rt(n, PAD8(n), P_STRIDE(n), m->stage_p[k], w, lp);
            for (i = 0; i < n; i++) e[i] += dx * lp[i];
        }
        lu_solve(n, m->stage_lu[k], m->stage_piv[k], e);
        for (i = 0; i < n; i++) w[i] += e[i];
    }
    for (i = 0; i < n; i++) e[i] = (i == i01 ? v_t : v_m) * w[i];
    spmv(n, &t.d_sp, e, q);
    (void)d;
}

/* q = D (v o W) for set k, where A W = r, A = L(X) + D gamma h V (stepper._stage_solve and the products after
 * it), from the tables of A0 at (X0, V0, h0): W0 = A0^-1 r, then one refinement step W = W0 + A0^-1 (A0 - A) W0 with
 * A0 - A = (X0 - X) L'(X0) + D (gh0 V0 - gh V) + O(dX^2), unless A0 is A.
 * The step needs W only through D W and W_01 (v and gamma h V take one value at (0, 1) and another elsewhere), so W
 * itself is never formed: D W0 = K r and W0_01 = a.r come from a pass over stage_k, L'(X0) W0 = P r from one over
 * stage_p, and the refinement adds K e and a.e (P first: stage_k is then still in the L1 cache for both of its).  K, a and P are left solves with A0 (each row backward stable), so D W is as
 * accurate as through an LU solve; an explicit A0^-1 would lose cond(A0) ~ 1e7 on it.
 * dg_m, dg_t: gh0 V0 - gh V off and at (0, 1); d: column (0, 1) of D (zero for the sine set) */
static LANE_INLINE void stage_apply(const ModelData *m, int k, int n, double dx, double dg_m, double dg_t,
                                    double v_m, double v_t, const double *d, int exact, const double *r, double *q)
{
    double y[K_STRIDE(N_MAX)], y2[K_STRIDE(N_MAX)], lp[P_STRIDE(N_MAX)], e[N_MAX];
    const double *kt = m->stage_k[k], *pt = m->stage_p[k];
    int i, kw = PAD8(n + 1), ks = K_STRIDE(n);
    if (m->stage_pending[k]) {   /* the tables are not made yet: through the LU, as numpy does */
        stage_apply_lu(m, k, n, dx, dg_m, dg_t, v_m, v_t, d, exact, r, q);
        return;
    }
    if (exact) colsum(n, kw, ks, kt, r, y);
    else {
        colsum(n, PAD8(n), P_STRIDE(n), pt, r, lp);   /* L'(X0) W0 */
        colsum(n, kw, ks, kt, r, y);                  /* D W0, W0_01 */
        /* e = (A0 - A) W0 = dx L'(X0) W0 + D (dghv o W0) */
        for (i = 0; i < n; i++) e[i] = dx * lp[i] + (dg_m * y[i] + (dg_t - dg_m) * y[n] * d[i]);
        colsum(n, kw, ks, kt, e, y2);
        for (i = 0; i <= n; i++) y[i] += y2[i];   /* D W, W_01 */
    }
    for (i = 0; i < n; i++) q[i] = v_m * y[i] + (v_t - v_m) * y[n] * d[i];
}

/* stage_apply for each set, its sizes constants */
LANE_CLONES
static void stage_apply_cos(const ModelData *m, double dx, double dg_m, double dg_t, double v_m, double v_t,
                            const double *d, int exact, const double *r, double *q)
{
    stage_apply(m, 0, N_C, dx, dg_m, dg_t, v_m, v_t, d, exact, r, q);
}

LANE_CLONES
static void stage_apply_sin(const ModelData *m, double dx, double dg_m, double dg_t, double v_m, double v_t,
                            const double *d, int exact, const double *r, double *q)
{
    stage_apply(m, 1, N_S, dx, dg_m, dg_t, v_m, v_t, d, exact, r, q);
}

/* one SDIRK2 step of set k in the W variables (stepper.FixedStepCore.step): M_NH alpha from m->nh into nh_new */
static void advance_set(const ModelData *m, int k, const SetTables *t, const double *tau, const Flow *f, double h,
                        double dx, int exact, double *nh_new)
{
    static const double gam = GAMMA_SDIRK;
    double gh = gam * h, dtau[N_MAX], r[N_MAX], q[N_MAX], dg_m, dg_t, v_t;
    const double *d = m->stage_d01[k];
    const double *base = m->nh + k * N_C;   /* M_NH alpha */
    int i, n = t->n;
    /* v = V_T at (0, 1) (cosine set) and V_m elsewhere; gh0 V0 - gh V the same way */
    v_t = t->i01 >= 0 ? f->v_t : f->v_m;
    dg_m = (n > 1 || t->i01 != 0) ? m->stage_ghv[k][t->i01 == 0 ? 1 : 0] - gh * f->v_m : 0.0;
    dg_t = t->i01 >= 0 ? m->stage_ghv[k][t->i01] - gh * f->v_t : dg_m;
    spmv(n, &t->d_sp, tau, dtau);
    for (i = 0; i < n; i++) r[i] = base[i] + gh * dtau[i];
    (k == 0 ? stage_apply_cos : stage_apply_sin)(m, dx, dg_m, dg_t, f->v_m, v_t, d, exact, r, q);
    /* M_NH alpha* of stage 1 = D (tau - V W1); the second stage's right-hand side */
    for (i = 0; i < n; i++) r[i] = base[i] + ((1.0 - gam) * h) * (dtau[i] - q[i]) + gh * dtau[i];
    (k == 0 ? stage_apply_cos : stage_apply_sin)(m, dx, dg_m, dg_t, f->v_m, v_t, d, exact, r, q);
    /* M_NH alpha_new = L W2 = r2 - gamma h D V W2 (the stage equation) */
    for (i = 0; i < n; i++) nh_new[i] = r[i] - gh * q[i];
}

/* the stage tables (stage_k, stage_p) at these coefficients, and gamma h V beside them (FixedStepCore._factorise; THEORY
 * 2.7, 12); the cosine set's L(X) is left in l_cos for the mean-inflow row of the same step, and with a wake the
 * L(X) formed here serves its adjoint while X stays the same */
static int factorise(ModelData *m, const Flow *f, double h, const double *key, double *l_cos, char *msg, int len)
{
    double L[N_MAX * N_MAX], S[N_MAX * N_MAX], *kt, *pt;
    int piv[N_MAX], k, i, j, info;
    m->stage_pending[0] = m->stage_pending[1] = 0;
    for (k = 0; k < 2; k++) {
        SetTables t;
        double *ghv = m->stage_ghv[k];
        int n;
        set_tables(k, &t);
        n = t.n;
        if (n == 0) continue;
        influence(&t, f->x, L, 0);
        if (k == 0) memcpy(l_cos, L, sizeof(double) * n * n);
        if (N_WAKE > 0) memcpy(k == 0 ? m->l_cache_c : m->l_cache_s, L, sizeof(double) * n * n);
        for (i = 0; i < n; i++) ghv[i] = (GAMMA_SDIRK * h) * (i == t.i01 ? f->v_t : f->v_m);
        /* L + D (gamma h V), D sparse (the numpy core rounds it the same way) */
        memcpy(S, L, sizeof(double) * n * n);
        for (i = 0; i < n; i++)
            for (j = t.d_sp.row[i]; j < t.d_sp.row[i + 1]; j++) {
                int c = t.d_sp.col[j];
                S[i * n + c] += t.d_sp.val[j] * ghv[c];
            }
        info = lu_factor(n, S, piv);
        if (info) {
            m->stage_valid = 0;
            snprintf(msg, len, "stage matrix of set %d is singular (pivot %d)", k, info);
            return -1;
        }
        /* the right-hand sides by rows, D^T and e_01 in stage_k, L'(X)^T in stage_p, then A^T X = them */
        influence(&t, f->x, L, 1);   /* L'(X) */
        kt = m->stage_k[k];
        pt = m->stage_p[k];
        memset(kt, 0, sizeof(m->stage_k[k]));
        memset(pt, 0, sizeof(m->stage_p[k]));
        for (i = 0; i < n; i++)
            for (j = t.d_sp.row[i]; j < t.d_sp.row[i + 1]; j++) kt[(size_t)t.d_sp.col[j] * K_STRIDE(n) + i] = t.d_sp.val[j];
        if (t.i01 >= 0) kt[(size_t)t.i01 * K_STRIDE(n) + n] = 1.0;
        for (i = 0; i < n; i++)
            for (j = 0; j < n; j++) pt[(size_t)j * P_STRIDE(n) + i] = L[i * n + j];
        memcpy(m->stage_lu[k], S, sizeof(double) * n * n);
        memcpy(m->stage_piv[k], piv, sizeof(int) * n);
        m->stage_pending[k] = 1;   /* the tables' solves: on the next steps (make_pending_tables) */
        memset(m->stage_d01[k], 0, sizeof(m->stage_d01[k]));   /* column (0, 1) of D */
        for (i = 0; i < n; i++)
            for (j = t.d_sp.row[i]; j < t.d_sp.row[i + 1]; j++) if (t.d_sp.col[j] == t.i01) m->stage_d01[k][i] = t.d_sp.val[j];
    }
    if (N_WAKE > 0) { m->l_cache_x = f->x; m->l_cache_valid = 1; }
    memcpy(m->stage_key, key, sizeof(m->stage_key));
    m->stage_valid = 1;
    return 0;
}

/* the tables of the first set still pending (factorise leaves their right-hand sides in place): one set per step,
 * so that no step carries a whole refresh (the LU, then both sets' transposed solves) */
static void make_pending_tables(ModelData *m)
{
    int k = m->stage_pending[0] ? 0 : 1;
    if (!m->stage_pending[k]) return;
    (k == 0 ? stage_tables_cos : stage_tables_sin)(m->stage_lu[k], m->stage_piv[k], m->stage_k[k], m->stage_p[k]);
    m->stage_pending[k] = 0;
}

/* one internal step of length h = Omega dt in rotor time (inflow_core.stepper.FixedStepCore.step) */
static int core_step(ModelData *m, const double *tau, double mu, double lf, double h, char *msg, int len)
{
    double lam_mid, new_lambda, next_nh[N_ALL], key[4], dx;
    double l_cos[N_C * N_C];   /* the cosine set's L(X), when this step forms it (a refresh) */
    int piv[N_MAX], k, i, j, exact, have_l_cos = 0;
    Flow f;
    if (!m->has_prev || m->h_prev <= 0.0) lam_mid = m->lambda_m;
    else lam_mid = m->lambda_m + 0.5 * (h / m->h_prev) * (m->lambda_m - m->lambda_prev);
    f = rotor_flow(lam_mid, mu, lf);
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
            skew_parameter(lam, mu, lf, &x, &dx);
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
    m->clamp_count += f.clamped;
    m->skew = f.skew; m->skew_x = f.x; m->v_t = f.v_t; m->v_m = f.v_m;
    return 0;
}

int model_step(ModelData *m, double dt, char *msg, int len)
{
    double tau[N_ALL], rotated[N_ALL];
    Nondim d;
    if (model_check_inputs(m, msg, len)) return -1;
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
    loads(m, &d, tau);
    m->mu = d.mu; m->lambda_f = d.lambda_f;
    if (core_step(m, tau, d.mu, d.lambda_f, m->rotor_speed * dt, msg, len)) return -1;
    if (N_WAKE > 0) {   /* the loads in hub axes: the wake's adjoint terms */
        rotate_states(tau, m->tau_hub, -m->beta);
        if (m->steps % WAKE_SAMPLE_STEPS == 0) wake_push(m);
    }
    return 0;
}


/* the MD weight of the blend at a point of hub position (x, y) and eta (outputs.FieldMap.md_weight_at, THEORY 4.5) */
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
    if (m->rotation_sense < 0)   /* mirror y */
        for (i = 0; i < N_S; i++) hub_nh[N_C + i] = -hub_nh[N_C + i];
    /* the field maps times M_NH^-1, applied to M_NH alpha (1e3 times less rounding than through alpha for (12, 8)),
     * stored by state (generate.tables): NH w at every output point; MD w, u and v at the field probes.  The disk
     * grid is on the disk (eta = 0), where the MD weight is 0 (THEORY 4.5): NH w alone */
    output_maps(hub_nh, lam, field);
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

double *model_variable(ModelData *m, unsigned vr, int scalar_arrays, size_t *count, int *writable)
{
    *count = 1;
    *writable = 0;
    switch (vr) {
    case VR_ROTOR_SPEED: *writable = 1; return &m->rotor_speed;
    case VR_AIR_DENSITY: *writable = 1; return &m->air_density;
    case VR_FREESTREAM_X: *writable = 1; return &m->freestream[0];
    case VR_FREESTREAM_Y: *writable = 1; return &m->freestream[1];
    case VR_FREESTREAM_Z: *writable = 1; return &m->freestream[2];
    case VR_THRUST: *writable = 1; return &m->thrust;
    case VR_ROLL_MOMENT: *writable = 1; return &m->roll_moment;
    case VR_PITCH_MOMENT: *writable = 1; return &m->pitch_moment;
    case VR_RADIUS: *writable = 2; return &m->radius;
    case VR_ROTATION_SENSE: *writable = 2; return &m->rotation_sense;
    case VR_LAMBDA_0: return &m->lambda_0;
    case VR_LAMBDA_1C: return &m->lambda_1c;
    case VR_LAMBDA_1S: return &m->lambda_1s;
    case VR_MEAN_INFLOW: return &m->lambda_m;
    case VR_WAKE_SKEW: return &m->skew;
    case VR_MASS_FLOW: return &m->v_m;
    default: break;
    }
    if (!scalar_arrays && vr == VR_DISK_INFLOW) { *count = N_GRID; return m->disk_w; }
    if (N_TAU > 0 && !scalar_arrays && vr == VR_TAU) { *count = N_TAU; *writable = 1; return m->tau_in; }
    if (N_TAU > 0 && scalar_arrays && vr >= VR_TAU && vr < VR_TAU + N_TAU) { *writable = 1; return &m->tau_in[vr - VR_TAU]; }
    if (scalar_arrays && vr >= VR_DISK_INFLOW && vr < VR_DISK_INFLOW + N_GRID) return &m->disk_w[vr - VR_DISK_INFLOW];
    if (vr >= VR_PROBE0 && vr < VR_PROBE0 + 3 * N_PROBE) return &m->probe_uvw[vr - VR_PROBE0];
    return NULL;
}
