/* rotor-inflow FMU: the vortex-ring state's mass-flow law, Johnson's empirical curve (inflow_core/vrs.py, the same
 * operations in the same order; docs/theory.md §7.6).  Model 1: the baseline (f = 0), 2: with the vortex-ring
 * increment (f = 1); 0 (momentum theory) never calls here. */
#include <math.h>

#include "model_internal.h"

/* [Johnson 2005] Table 4 (inflow_core.vrs.JOHNSON_NODES), over v_h */
#define VZA (-1.5)
#define VZB (-2.1)
#define VXC 0.75
#define VZD (-0.2)
#define VZN (-0.45)
#define TOTALN 0.85
#define VZX (-1.5)
#define TOTALX 1.25
#define VZE (-2.0)
#define VXM 0.95
#define JOHNSON_FADE 0.1   /* the C1 blends below VxC and VxM (vrs.JOHNSON_FADE) */
#define KAPPA 1.0
#define DIFF_STEP 1e-6     /* vrs._DIFF_STEP: the central difference of g(lambda_h) */

double c1_ramp(double t)
{
    if (t <= 0.0) return 0.0;
    if (t >= 1.0) return 1.0;
    return t * t * (3.0 - 2.0 * t);
}

static double momentum_f(double v, double vx, double vz)
{
    double u = vz + v;
    return v * v * (vx * vx + u * u) - 1.0;
}

static double root_in(double lo, double hi, double vx, double vz)
{
    double v = 0.5 * (lo + hi);
    int it;
    for (it = 0; it < 200; it++) {
        double f = momentum_f(v, vx, vz), u, df, nxt;
        if (f == 0.0) return v;
        if (f < 0.0) lo = v; else hi = v;
        u = vz + v;
        df = 2.0 * v * (vx * vx + u * u + v * u);
        nxt = df > 0.0 ? v - f / df : 0.5 * (lo + hi);
        if (!(lo < nxt && nxt < hi)) nxt = 0.5 * (lo + hi);
        if (fabs(nxt - v) <= 4e-16 * nxt || hi - lo <= 4e-16 * hi) return nxt;
        v = nxt;
    }
    return v;
}

/* (v, dv/dvz) of momentum theory on the normal (largest root) or windmill (smallest) branch (vrs.momentum_root) */
static double momentum_root(double vx, double vz, int normal, double *dv)
{
    double top = fmax(1.0, 1.0 - vz), disc = vz * vz - 8.0 * vx * vx, v, u;
    if (vz >= 0.0 || disc <= 0.0) v = root_in(0.0, top, vx, vz);
    else {
        double s = sqrt(disc), c_lo = (-3.0 * vz - s) / 4.0, c_hi = (-3.0 * vz + s) / 4.0;
        int low_exists = momentum_f(c_lo, vx, vz) >= 0.0, high_exists = momentum_f(c_hi, vx, vz) <= 0.0;
        int high = normal ? high_exists : !low_exists;
        v = high ? root_in(c_hi, top, vx, vz) : root_in(0.0, c_lo, vx, vz);
    }
    u = vz + v;
    *dv = -v * u / (vx * vx + u * u + v * u);
    return v;
}

static double hermite(double z, double z0, double f0, double d0, double z1, double f1, double d1, double *slope)
{
    double h = z1 - z0, t = (z - z0) / h;
    double h00 = 2 * pow(t, 3) - 3 * pow(t, 2) + 1, h10 = pow(t, 3) - 2 * pow(t, 2) + t;
    double h01 = -2 * pow(t, 3) + 3 * pow(t, 2), h11 = pow(t, 3) - pow(t, 2);
    double g00 = 6 * pow(t, 2) - 6 * t, g10 = 3 * pow(t, 2) - 4 * t + 1, g01 = -6 * pow(t, 2) + 6 * t;
    double g11 = 3 * pow(t, 2) - 2 * t;
    *slope = (g00 * f0 + g10 * h * d0 + g01 * f1 + g11 * h * d1) / h;
    return h00 * f0 + h10 * h * d0 + h01 * f1 + h11 * h * d1;
}

static double det3(double m[3][3])
{
    return (m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) - m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0])
            + m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]));
}

/* v = b z + c z^2 + d z^3 from three (point, order, value) conditions (vrs._no_constant_cubic, Cramer's rule) */
static double no_constant_cubic(double z, const double zp[3], const int order[3], const double val[3], double *slope)
{
    double a[3][3], d, coef[3];
    int i, k;
    for (i = 0; i < 3; i++) {
        if (order[i] == 0) { a[i][0] = zp[i]; a[i][1] = zp[i] * zp[i]; a[i][2] = pow(zp[i], 3); }
        else { a[i][0] = 1.0; a[i][1] = 2.0 * zp[i]; a[i][2] = 3.0 * zp[i] * zp[i]; }
    }
    d = det3(a);
    for (k = 0; k < 3; k++) {
        double m[3][3];
        int r, c;
        for (r = 0; r < 3; r++) for (c = 0; c < 3; c++) m[r][c] = c == k ? val[r] : a[r][c];
        coef[k] = det3(m) / d;
    }
    *slope = coef[0] + 2.0 * coef[1] * z + 3.0 * coef[2] * z * z;
    return coef[0] * z + coef[1] * z * z + coef[2] * pow(z, 3);
}

static void baseline_ends(double vx, double *a, double *b)
{
    double r = vx / VXC;
    *a = VZA + 0.2 * r * r;
    *b = VZB + 0.2 * r * r;
    if (r > 0.5) *b += 0.7 * (*a - *b) * pow(2.0 * r - 1.0, 3);
}

static double baseline(double vx, double vz, double *dv)
{
    double a, b, va, sa, vb, sb, cv, cs, w, mv, ms;
    double zp[3], val[3];
    int order[3] = {0, 1, 0};
    if (vz >= 0.0 || vx >= VXC) return momentum_root(vx, vz, 1, dv);
    baseline_ends(vx, &a, &b);
    if (vz >= a) return momentum_root(vx, vz, 1, dv);
    if (vz <= b) return momentum_root(vx, vz, 0, dv);
    va = momentum_root(vx, a, 1, &sa);
    vb = momentum_root(vx, b, 0, &sb);
    zp[0] = a; zp[1] = a; zp[2] = b;
    val[0] = va; val[1] = sa; val[2] = vb;
    cv = no_constant_cubic(vz, zp, order, val, &cs);
    w = c1_ramp((VXC - vx) / JOHNSON_FADE);
    if (w == 1.0) { *dv = cs; return cv; }
    mv = momentum_root(vx, vz, 1, &ms);
    *dv = ms + w * (cs - ms);
    return mv + w * (cv - mv);
}

static double hover_normal(double vz) { return -0.5 * vz + sqrt(0.25 * vz * vz + 1.0); }

static double increment(double vx, double vz, double *dinc)
{
    double q, s, mid, half, n_, x_, e_, amp, dn, dx, val, slope, sn, sx, w, tmp;
    *dinc = 0.0;
    if (vz >= 0.0 || vx >= VXM) return 0.0;
    q = vx / VXM;
    s = 1.0 - q * q;
    mid = 0.5 * (VZN + VZX);
    half = 0.5 * (VZN - VZX);
    n_ = mid + half * pow(s, 0.2);
    x_ = mid - half * pow(s, 1.5);
    e_ = VZE + (x_ - VZX);
    if (vz <= e_ || vz >= VZD) return 0.0;
    amp = sqrt(1.0 - pow(q, 6));
    dn = (TOTALN - (VZN + hover_normal(VZN))) * amp;
    dx = (TOTALX - (VZX + hover_normal(VZX))) * amp;
    if (vz >= n_) {
        baseline(vx, n_, &tmp);
        sn = -(1.0 + tmp);
        val = hermite(vz, VZD, 0.0, 0.0, n_, dn, sn, &slope);
    } else if (vz >= x_) {
        baseline(vx, n_, &tmp);
        sn = -(1.0 + tmp);
        baseline(vx, x_, &tmp);
        sx = -(1.0 + tmp);
        val = hermite(vz, x_, dx, sx, n_, dn, sn, &slope);
    } else {
        double zp[3], vv[3];
        int order[3] = {0, 1, 0};
        baseline(vx, x_, &tmp);
        sx = -(1.0 + tmp);
        zp[0] = x_; zp[1] = x_; zp[2] = e_;
        vv[0] = dx; vv[1] = sx; vv[2] = 0.0;
        val = no_constant_cubic(vz, zp, order, vv, &slope);
    }
    w = c1_ramp((VXM - vx) / JOHNSON_FADE);
    *dinc = w * slope;
    return w * val;
}

/* (v, dv/dvz) over v_h of the curve at vx >= 0, vz (vrs.johnson_curve; the caller passes finite values) */
static double johnson_curve(double vx, double vz, int model, double *dv)
{
    double v = baseline(vx, vz, dv);
    if (model == 2) {
        double dinc, inc = increment(vx, vz, &dinc);
        v = v + inc;
        *dv = *dv + dinc;
    }
    *dv = KAPPA * *dv;
    return KAPPA * v;
}

double vrs_steady_mean_inflow(double ct, double mu, double lambda_f, int model)
{
    double lam_h = sqrt(fabs(ct) / 2.0), sign, dv;
    if (lam_h == 0.0) return 0.0;
    sign = ct > 0.0 ? 1.0 : -1.0;
    return sign * lam_h * johnson_curve(fabs(mu) / lam_h, sign * lambda_f / lam_h, model, &dv);
}

static double curve_inflow(double lam_h, double mu, double lambda_f, int model)
{
    double dv;
    return lam_h * johnson_curve(mu / lam_h, lambda_f / lam_h, model, &dv);
}

/* lambda_h > 0 with g(lambda_h) = lambda_m (vrs.curve_thrust: a bracket, then Illinois regula falsi) */
static double curve_thrust(double lambda_m, double mu, double lambda_f, int model)
{
    double lo = lambda_m / 2.8, g_lo = curve_inflow(lo, mu, lambda_f, model) - lambda_m, vt, hi, g_hi;
    int it, side = 0;
    if (g_lo >= 0.0) return lo;
    vt = hypot(mu, lambda_f + lambda_m);
    hi = fmax(sqrt(lambda_m * vt), lo) * 1.5;
    g_hi = curve_inflow(hi, mu, lambda_f, model) - lambda_m;
    for (it = 0; it < 2100; it++) {
        if (g_hi >= 0.0) break;
        lo = hi; g_lo = g_hi;
        hi *= 2.0;
        g_hi = curve_inflow(hi, mu, lambda_f, model) - lambda_m;
    }
    for (it = 0; it < 200; it++) {
        double mid = (lo * g_hi - hi * g_lo) / (g_hi - g_lo), g;
        if (!(lo < mid && mid < hi)) mid = 0.5 * (lo + hi);
        if (!(lo < mid && mid < hi) || hi - lo <= 4e-16 * hi) break;
        g = curve_inflow(mid, mu, lambda_f, model) - lambda_m;
        if (g == 0.0) return mid;
        if (g < 0.0) {
            lo = mid; g_lo = g;
            if (side == -1) g_hi *= 0.5;
            side = -1;
        } else {
            hi = mid; g_hi = g;
            if (side == 1) g_lo *= 0.5;
            side = 1;
        }
    }
    return fabs(g_lo) <= fabs(g_hi) ? lo : hi;
}

/* V_m raised to V_T and the MIN_MASS_FLOW floor on V_T, counted (vrs._with_floors) */
static Flow with_floors(double v_t, double v_m, Flow base)
{
    base.clamped = 0;
    if (v_t < MIN_MASS_FLOW) { v_t = MIN_MASS_FLOW; base.clamped = 1; }
    base.v_t = v_t;
    base.v_m = fmax(v_m, v_t);
    return base;
}

/* V_T, V_m, chi of the curve's mass-flow law for the state's mean inflow (vrs.vrs_flow) */
Flow vrs_flow(double lambda_m, double mu, double lambda_f, int model)
{
    Flow base = model_rotor_flow(lambda_m, mu, lambda_f);
    double sign, lam, lf, vt, lam_h_mom, lam_h, v_t, up, down, slope, v_m;
    if (lambda_m == 0.0) return base;
    sign = lambda_m > 0.0 ? 1.0 : -1.0;
    lam = fabs(lambda_m); lf = sign * lambda_f; mu = fabs(mu);
    vt = hypot(mu, lf + lam);
    lam_h_mom = sqrt(lam * vt);
    if (lam_h_mom > 0.0) {
        double v_curve = curve_inflow(lam_h_mom, mu, lf, model);
        if (fabs(v_curve - lam) <= 1e-12 * lam) {   /* the curve is momentum theory here, on the state's branch */
            if (base.clamped == 0 && base.v_m >= base.v_t) return base;
            return with_floors(vt, vt > 0.0 ? (mu * mu + (lf + lam) * (lf + 2.0 * lam)) / vt : 0.0, base);
        }
    }
    lam_h = curve_thrust(lam, mu, lf, model);
    v_t = lam_h * lam_h / lam;
    up = curve_inflow(lam_h * (1.0 + DIFF_STEP), mu, lf, model);
    down = curve_inflow(lam_h * (1.0 - DIFF_STEP), mu, lf, model);
    slope = (up - down) / (2.0 * DIFF_STEP * lam_h);
    v_m = slope > 0.0 ? 2.0 * lam_h / slope : 0.0;
    return with_floors(v_t, v_m, base);
}
