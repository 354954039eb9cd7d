/* rotor-inflow FMU: the wake probes below the disk, by the adjoint theorem with delays (docs/theory.md §5.1-5.2;
 * rotor_inflow_fmu.wake_tables and its numpy oracle in reference.py). */
#include <math.h>
#include <string.h>

#include "linalg.h"

/* ---------------------------------------------------------------------------------------------------------- */
/* wake probes below the disk: the adjoint theorem with delays (rotor_inflow_fmu.wake_tables, docs/theory.md §5.1-5.2)   */
/* ---------------------------------------------------------------------------------------------------------- */
/* the states in the hub frame: wind -> hub azimuth, and a clockwise rotor's y mirrored (FieldMap at hub points) */
static void hub_states(const ModelData *m, const double *wind, double *hub)
{
    int i;
    rotate_states(wind, hub, -m->beta);
    if (m->rotation_sense < 0) for (i = 0; i < N_S; i++) hub[N_C + i] = -hub[N_C + i];
}

void wake_hub_states(const ModelData *m, double *hub) { hub_states(m, m->nh, hub); }

/* hub_x: M_NH alpha in the hub frame (the wake tables act on it); tau_hub: the loads in hub axes */
void wake_push(ModelData *m, const double *hub_x, const double *tau_hub)
{
    long slot = m->hist_count % WAKE_LEVELS;
    memcpy(m->hist_x + slot * N_ALL, hub_x, sizeof(double) * N_ALL);
    memcpy(m->hist_tau + slot * N_ALL, tau_hub, sizeof(double) * N_ALL);
    m->hist_count++;
}

/* a trimmed start: the initial state and loads held for all past time */
void wake_fill(ModelData *m)
{
    double hub[N_ALL];
    long k;
    m->since_sample = 0.0;
    if (N_WAKE == 0) return;
    m->hist_count = 0;
    wake_hub_states(m, hub);
    for (k = 0; k < WAKE_LEVELS; k++) wake_push(m, hub, m->tau_hub);
}

#if N_WAKE > 0
/* the quasi-steady adjoint states of loads given in the hub axes of the model orientation, in the hub frame, as
 * M_NH Lambda = L(X) V^-1 S tau per set, in the wind frame (docs/theory.md §5.2; inflow_core.wake.RotorWake._adjoint): the
 * wake tables act on M_NH-products.  Lt_c, Lt_s: L(X)^T per set (its columns contiguous) */
LANE_CLONES
static void adjoint_hub(const ModelData *m, const double *Lt_c, const double *Lt_s, const double *tau_hm, double *out)
{
    double w[N_ALL], z[N_MAX], lam[N_ALL];
    int k, i;
    rotate_states(tau_hm, w, m->beta);
    memset(lam, 0, sizeof(lam));
    for (k = 0; k < 2; k++) {
        SetTables t;
        set_tables(k, &t);
        if (t.n == 0) continue;
        const double *Lt = k == 0 ? Lt_c : Lt_s;
        double *y = lam + k * N_C;
        int r, c;
        for (i = 0; i < t.n; i++) z[i] = t.s[i] * w[k * N_C + i] / (i == t.i01 ? m->v_t : m->v_m);
        /* L z by the columns of z's nonzeros: loads sit on the odd states, mostly on three of them (thrust and hub
         * moments) unless the tau input is used; zero columns add exact zeros (the sum differs only in its order).
         * Each column is a row of L^T: every element's sum in column order, the elements in vector lanes */
        memset(y, 0, sizeof(double) * t.n);
        for (c = 0; c < t.n; c++) {
            const double *col = Lt + (size_t)c * t.n;
            double zc = z[c];
            if (zc == 0.0) continue;
            for (r = 0; r < t.n; r++) y[r] += col[r] * zc;
        }
    }
    hub_states(m, lam, out);
}

/* the state vector `back` seconds before now, linear in time between the samples (the current state is the newest) */
static void wake_delayed(const ModelData *m, const double *now, const double *hist, double back, double *out)
{
    double age0 = m->since_sample, f, k;
    const double *a, *b;
    long lo;
    int i;
    if (back <= age0) {
        f = age0 > 0.0 ? back / age0 : 0.0;
        a = now;
        b = hist + ((m->hist_count - 1) % WAKE_LEVELS) * N_ALL;
    } else {
        k = (back - age0) / WAKE_SAMPLE_S;
        lo = (long)floor(k);
        if (lo > WAKE_LEVELS - 2) lo = WAKE_LEVELS - 2;
        f = k - (double)lo;
        if (f > 1.0) f = 1.0;
        a = hist + ((m->hist_count - 1 - lo) % WAKE_LEVELS) * N_ALL;
        b = hist + ((m->hist_count - 2 - lo) % WAKE_LEVELS) * N_ALL;
    }
    for (i = 0; i < N_ALL; i++) out[i] = (1.0 - f) * a[i] + f * b[i];
}
#endif

#if N_WAKE > 0
/* ---- C1 interpolation on the table nodes: monotone cubic Hermite (Fritsch-Carlson, as scipy's PchipInterpolator)
 * in each direction, so the probe velocity and its derivatives in skew and azimuth have no break at a node
 * (wake_tables.pchip_unit and pchip_stencil, its numpy twin) ---- */

/* the slope at a node between steps a and b (harmonic mean of two steps of one sign, else 0) */
static double pchip_slope(double a, double b) { return a * b > 0.0 ? 2.0 * a * b / (a + b) : 0.0; }

static double sign_of(double x) { return (double)((x > 0.0) - (x < 0.0)); }

/* the slope at an end node from its step m0 and the next one m1 (scipy's three-point formula, shape preserving) */
static double pchip_end(double m0, double m1)
{
    double d = 0.5 * (3.0 * m0 - m1);
    if (sign_of(d) != sign_of(m0)) return 0.0;
    if (sign_of(m0) != sign_of(m1) && fabs(d) > 3.0 * fabs(m0)) return 3.0 * m0;
    return d;
}

/* the interpolant at t in [0, 1] between y1 and y2 on unit spacing; y0 (has0) and y3 (has3) the neighbours */
static double pchip_unit(double y0, double y1, double y2, double y3, int has0, int has3, double t)
{
    double t2 = t * t, t3 = t2 * t, delta = y2 - y1, d1, d2;
    if (has0) d1 = pchip_slope(y1 - y0, delta);
    else d1 = has3 ? pchip_end(delta, y3 - y2) : delta;
    if (has3) d2 = pchip_slope(delta, y3 - y2);
    else d2 = has0 ? pchip_end(delta, y1 - y0) : delta;
    return (2.0 * t3 - 3.0 * t2 + 1.0) * y1 + (t3 - 2.0 * t2 + t) * d1 + (-2.0 * t3 + 3.0 * t2) * y2
           + (t3 - t2) * d2;
}

/* 4 x 4 node values (skew row a = i-1 .. i+2, azimuth b = j-1 .. j+2) to the point (fc, fb) of cell (i, j): along the
 * azimuth (periodic) on each skew row, then along the skew (rows before 0 or after the last node absent) */
static double pchip_stencil(const double y[4][4], int has0, int has3, double fc, double fb)
{
    double z[4] = {0.0, 0.0, 0.0, 0.0};
    int a;
    for (a = 0; a < 4; a++) {
        if ((a == 0 && !has0) || (a == 3 && !has3)) continue;
        z[a] = pchip_unit(y[a][0], y[a][1], y[a][2], y[a][3], 1, 1, fb);
    }
    return pchip_unit(z[0], z[1], z[2], z[3], has0, has3, fc);
}
#endif

#if N_WAKE > 0
/* *out[k] += rows[k] . x for the n rows of N_ALL entries, each sum in four lanes (element s in lane s mod 4, the
 * lanes added as dot4 adds them) and four rows at a time: the sixteen chains of additions overlap and fill the
 * vector units (one serial sum would wait on every addition's latency); the order is the code's, so every clone
 * gives the same bits */
#define WAKE_LANES 4
LANE_CLONES
static void wake_rows_dot(int n, const double *const *rows, const double *x, double *const *out)
{
    int k = 0, s, l, q;
    for (; k < n; k += 4) {
        int nq = n - k < 4 ? n - k : 4;
        double acc[4][WAKE_LANES] = {{0.0}};
        for (s = 0; s + WAKE_LANES <= N_ALL; s += WAKE_LANES)
            for (q = 0; q < 4; q++) {
                const double *r = rows[k + (q < nq ? q : 0)] + s;
                for (l = 0; l < WAKE_LANES; l++) acc[q][l] += r[l] * x[s + l];
            }
        for (q = 0; q < nq; q++) {
            const double *r = rows[k + q];
            for (l = 0; s + l < N_ALL; l++) acc[q][l] += r[s + l] * x[s + l];   /* the tail past the last whole block */
            *out[k + q] += (acc[q][0] + acc[q][1]) + (acc[q][2] + acc[q][3]);
        }
    }
}

/* v(a) = v_F(b+, t - T) + v*_F(c+, t - T) - v*_F(d, t) at every wake probe, hub frame [m/s]; each term with the
 * high-skew downstream solution (rows 6-11 of T_WAKE_ROWS; the groups of wake_tables.WAKE_GROUPS) */
void wake_outputs(ModelData *m, const double *hub_nh, double scale)
{
    static const int row_lo[8] = {0, 3, 6, 7, 8, 9, 10, 11}, row_hi[8] = {3, 6, 7, 8, 9, 10, 11, 12};
    static const int adjoint_src[8] = {0, 1, 0, 1, 1, 0, 1, 0};
    double L_buf[N_MAX * N_MAX], L_c_buf[N_C * N_C], L_s_buf[N_MAX * N_MAX], lam_now[N_ALL], vec[N_ALL], td[N_ALL];
    const double *L_c = L_c_buf, *L_s = L_s_buf;   /* L(X)^T per set (adjoint_hub) */
    double chi = m->skew, sin_chi = sin(m->skew), bh, u, fc, fb, to_s;
    int p, i, j, k, g, r, s, a, b, has0, has3, n_dot;
    size_t node[4][4];
    const double *dot_rows[16 * 3];
    double *dot_out[16 * 3];
    SetTables t;
    if (m->l_cache_valid && m->l_cache_x == m->skew_x) {  /* the last refresh's L: the same X, the same matrices */
        L_c = m->l_cache_c;
        L_s = m->l_cache_s;
    } else {
        for (k = 0; k < 2; k++) {
            double *lt = k == 0 ? L_c_buf : L_s_buf;
            set_tables(k, &t);
            if (t.n == 0) continue;
            influence(&t, m->skew_x, L_buf, 0);
            for (i = 0; i < t.n; i++) for (j = 0; j < t.n; j++) lt[j * t.n + i] = L_buf[i * t.n + j];
        }
    }
    adjoint_hub(m, L_c, L_s, m->tau_hub, lam_now);
    if (chi > WAKE_CHI_MAX) { chi = WAKE_CHI_MAX; m->clamp_count++; }   /* skew held at the tables' last node */
    u = tan(chi) / WAKE_DTAN;                       /* the skew nodes are equally spaced in tan(chi) */
    i = (int)floor(u);
    if (i > WAKE_N_CHI - 2) i = WAKE_N_CHI - 2;
    fc = u - (double)i;
    bh = atan2(m->rotation_sense * sin(m->beta), cos(m->beta));     /* the wind's azimuth in the hub frame */
    if (bh < 0.0) bh += 2.0 * PI;
    u = bh / (2.0 * PI / WAKE_N_BETA);
    j = (int)floor(u);
    fb = u - (double)j;
    j %= WAKE_N_BETA;
    has0 = i > 0;
    has3 = i + 2 < WAKE_N_CHI;
    to_s = 1.0 / (m->v_t * m->rotor_speed);  /* path [R] -> delay [s] */
    for (p = 0; p < N_WAKE; p++) {
        double v[3] = {0.0, 0.0, 0.0}, yd[4], wd, reach[2], path[8], s_path = T_WAKE_Z[p] / cos(chi);
        double vn[3][4][4], yr[4][4];
        int held = 0, groups = 2;
        for (a = 0; a < 4; a++) {   /* the stencil's nodes (a skew row outside the table is not read) */
            int ia = i - 1 + a;
            for (b = 0; b < 4; b++) {
                int jb = (j - 1 + b + WAKE_N_BETA) % WAKE_N_BETA;
                node[a][b] = (size_t)(p * WAKE_N_CHI + (ia < 0 ? 0 : ia >= WAKE_N_CHI ? WAKE_N_CHI - 1 : ia))
                             * WAKE_N_BETA + jb;
                /* the downstream groups (rows 6-11) only where a node has them: elsewhere their rows are zero, and
                 * so are the downstream paths (wake_tables.T_WAKE_DS): skipping them changes no output */
                if ((a > 0 || has0) && (a < 3 || has3) && T_WAKE_DS[node[a][b]]) groups = 8;
                for (k = 0; k < 3; k++) vn[k][a][b] = 0.0;
            }
        }
        for (k = 0; k < 2; k++) {
            for (a = 0; a < 4; a++) for (b = 0; b < 4; b++) yr[a][b] = T_WAKE_R[node[a][b] * 2 + k];
            reach[k] = pchip_stencil((const double (*)[4])yr, has0, has3, fc, fb);
        }
        path[0] = path[1] = s_path;
        path[2] = path[3] = s_path + reach[0];
        path[4] = path[5] = s_path - reach[1] > 0.0 ? s_path - reach[1] : 0.0;  /* an adjoint advance stops at now */
        path[6] = path[7] = 0.0;
        for (g = 0; g < groups; g++) {
            double back = path[g] * to_s;
            if (back > WAKE_HISTORY_S) { back = WAKE_HISTORY_S; held = 1; }  /* delay held at the history */
            if (adjoint_src[g]) {
                wake_delayed(m, m->tau_hub, m->hist_tau, back, td);
                adjoint_hub(m, L_c, L_s, td, vec);
            } else {
                wake_delayed(m, hub_nh, m->hist_x, back, vec);
            }
            /* the group's rows at every node of the stencil, on the same delayed vector: listed, then their dot
             * products four at a time (wake_rows_dot) */
            n_dot = 0;
            for (a = 0; a < 4; a++) {
                if ((a == 0 && !has0) || (a == 3 && !has3)) continue;
                for (b = 0; b < 4; b++) {
                    const double *rows = T_WAKE_ROWS + node[a][b] * (size_t)(WAKE_ROWS * N_ALL);
                    for (r = row_lo[g]; r < row_hi[g]; r++) {
                        dot_rows[n_dot] = rows + (size_t)r * N_ALL;
                        dot_out[n_dot++] = &vn[r < 6 ? r % 3 : 2][a][b];
                    }
                }
            }
            wake_rows_dot(n_dot, dot_rows, vec, dot_out);
        }
        for (k = 0; k < 3; k++) v[k] = pchip_stencil((const double (*)[4])vn[k], has0, has3, fc, fb);
        m->clamp_count += held;  /* once per probe and step */
        for (k = 0; k < 4; k++) {
            const double *row = T_WAKE_D + (size_t)(k * N_WAKE + p) * N_ALL;  /* rows NH, MD, u, v at d = -a */
            double acc = 0.0;
            for (s = 0; s < N_ALL; s++) acc += row[s] * lam_now[s];
            yd[k] = acc;
        }
        wd = md_weight(m, T_WD_X[p], T_WD_Y[p], T_WD_ETA[p], sin_chi, cos(m->beta), sin(m->beta));
        v[0] -= yd[2];
        v[1] -= yd[3];
        v[2] -= yd[0] + wd * (yd[1] - yd[0]);
        for (k = 0; k < 3; k++) m->probe_uvw[3 * T_WAKE_SLOT[p] + k] = v[k] * scale;
    }
}
#endif
