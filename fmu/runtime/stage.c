/* rotor-inflow FMU: the SDIRK stage solves of one set (stepper.FixedStepCore.step, _stage_solve, _factorise;
 * docs/theory.md §2.7, 12) and the tables they stream. */
#include <stdio.h>
#include <string.h>

#include "linalg.h"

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

/* [D W, W_01] of A0 W = x (y[0..n), y[n]) through the LU of A0, while the set's tables are pending: what a pass
 * over stage_k gives once they are made; W itself in w (PAD8(n) entries, zero past n) */
static void lu_products(const ModelData *m, int k, int n, const double *x, double *y, double *w)
{
    int i;
    SetTables t;
    set_tables(k, &t);
    memcpy(w, x, sizeof(double) * (size_t)n);
    for (i = n; i < PAD8(n); i++) w[i] = 0.0;
    lu_solve(n, m->stage_lu[k], m->stage_piv[k], w);
    spmv(n, &t.d_sp, w, y);
    y[n] = t.i01 >= 0 ? w[t.i01] : 0.0;
}

/* q = D (v o W) for set k, where A W = r, A = L(X) + D gamma h V (stepper._stage_solve and the products after
 * it), from A0 at (X0, V0, h0): W0 = A0^-1 r, then one refinement step W = W0 + A0^-1 (A0 - A) W0 with
 * A0 - A = (X0 - X) L'(X0) + D (gh0 V0 - gh V) + O(dX^2), unless A0 is A.
 * The step needs W only through D W and W_01 (v and gamma h V take one value at (0, 1) and another elsewhere:
 * D (c o W) = c_m D W + (c_t - c_m) W_01 d), so W itself is never formed: D W0 = K r and W0_01 = a.r come from a
 * pass over stage_k, L'(X0) W0 = P r from one over stage_p, and the refinement adds K e and a.e (P first: the
 * sine set's stage_k is then still in the L1 cache for both of its).  K, a and P are left solves with A0 (each
 * row backward stable), so D W is as accurate as through an LU solve; an explicit A0^-1 would lose cond(A0) ~ 1e7
 * on it.  While the tables are pending, the same products come through the LU (lu_products), and L'(X0) W0 from
 * stage_p, which holds L'(X0)^T by rows until its solve (it is the right-hand side P is made from).
 * dg_m, dg_t: gh0 V0 - gh V off and at (0, 1); d: column (0, 1) of D (zero for the sine set) */
static LANE_INLINE void stage_apply(const ModelData *m, int k, int n, double dx, double dg_m, double dg_t,
                                    double v_m, double v_t, const double *d, int exact, const double *r, double *q)
{
    double y[K_STRIDE(N_MAX)], y2[K_STRIDE(N_MAX)], lp[P_STRIDE(N_MAX)], e[N_MAX], w[P_STRIDE(N_MAX)];
    const double *kt = m->stage_k[k], *pt = m->stage_p[k];
    int i, kw = PAD8(n + 1), ks = K_STRIDE(n), pending = m->stage_pending[k], need_lp = !exact && dx != 0.0;
    if (pending) {
        lu_products(m, k, n, r, y, w);   /* D W0, W0_01 */
        if (need_lp) colsum_rt(n, PAD8(n), P_STRIDE(n), pt, w, lp);   /* L'(X0) W0 */
    } else {
        if (need_lp) colsum(n, PAD8(n), P_STRIDE(n), pt, r, lp);   /* L'(X0) W0 = P r */
        colsum(n, kw, ks, kt, r, y);   /* D W0, W0_01 */
    }
    if (!need_lp) for (i = 0; i < n; i++) lp[i] = 0.0;
    if (!exact) {
        /* e = (A0 - A) W0 = dx L'(X0) W0 + D (dghv o W0) */
        for (i = 0; i < n; i++) e[i] = dx * lp[i] + (dg_m * y[i] + (dg_t - dg_m) * y[n] * d[i]);
        if (pending) lu_products(m, k, n, e, y2, w);
        else colsum(n, kw, ks, kt, e, y2);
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
void advance_set(const ModelData *m, int k, const SetTables *t, const double *tau, const Flow *f, double h,
                        double dx, int exact, double *nh_new)
{
    static const double gam = GAMMA_SDIRK;
    double gh = gam * h, gh0 = gam * m->stage_key[3], dtau[N_MAX], r[N_MAX], q[N_MAX], dg_m, dg_t, v_t;
    const double *d = m->stage_d01[k];
    const double *base = m->nh + k * N_C;   /* M_NH alpha */
    int i, n = t->n;
    /* v = V_T at (0, 1) (cosine set) and V_m elsewhere; gh0 V0 - gh V the same way (stage_key = X0, V_T0, V_m0, h0) */
    v_t = t->i01 >= 0 ? f->v_t : f->v_m;
    dg_m = gh0 * m->stage_key[2] - gh * f->v_m;
    dg_t = t->i01 >= 0 ? gh0 * m->stage_key[1] - gh * f->v_t : dg_m;
    spmv(n, &t->d_sp, tau, dtau);
    for (i = 0; i < n; i++) r[i] = base[i] + gh * dtau[i];
    (k == 0 ? stage_apply_cos : stage_apply_sin)(m, dx, dg_m, dg_t, f->v_m, v_t, d, exact, r, q);
    /* M_NH alpha* of stage 1 = D (tau - V W1); the second stage's right-hand side */
    for (i = 0; i < n; i++) r[i] = base[i] + ((1.0 - gam) * h) * (dtau[i] - q[i]) + gh * dtau[i];
    (k == 0 ? stage_apply_cos : stage_apply_sin)(m, dx, dg_m, dg_t, f->v_m, v_t, d, exact, r, q);
    /* M_NH alpha_new = L W2 = r2 - gamma h D V W2 (the stage equation) */
    for (i = 0; i < n; i++) nh_new[i] = r[i] - gh * q[i];
}

/* the stage matrices' LUs at these coefficients and the right-hand sides of their tables (FixedStepCore._factorise;
 * docs/theory.md §2.7, 12); the cosine set's L(X) is left in l_cos for the mean-inflow row of the same step, and with a wake the
 * L(X) formed here serves its adjoint while X stays the same */
int factorise(ModelData *m, const Flow *f, double h, const double *key, double *l_cos, char *msg, int len)
{
    double L[N_MAX * N_MAX], S[N_MAX * N_MAX], *kt, *pt;
    int piv[N_MAX], k, i, j, info;
    m->stage_pending[0] = m->stage_pending[1] = 0;
    for (k = 0; k < 2; k++) {
        SetTables t;
        double ghv[N_MAX];
        int n;
        set_tables(k, &t);
        n = t.n;
        if (n == 0) continue;
        influence(&t, f->x, L, 0);
        if (k == 0) memcpy(l_cos, L, sizeof(double) * n * n);
        if (N_WAKE > 0) {   /* L^T: the wake's adjoint takes L by columns */
            double *lt = k == 0 ? m->l_cache_c : m->l_cache_s;
            for (i = 0; i < n; i++) for (j = 0; j < n; j++) lt[j * n + i] = L[i * n + j];
        }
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
        for (i = 0; i < n; i++) m->stage_piv[k][i] = piv[i];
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
void make_pending_tables(ModelData *m)
{
    int k = m->stage_pending[0] ? 0 : 1;
    if (!m->stage_pending[k]) return;
    (k == 0 ? stage_tables_cos : stage_tables_sin)(m->stage_lu[k], m->stage_piv[k], m->stage_k[k], m->stage_p[k]);
    m->stage_pending[k] = 0;
}

