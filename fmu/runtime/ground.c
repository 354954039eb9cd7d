/* rotor-inflow FMU: the ground's image (docs/theory.md §7.5; the tables and the operations of
 * rotor_inflow_fmu.ground_tables, whose TabulatedGround is the oracle's twin of this file).
 *
 * The maps of the image, from the products g = M_NH alpha (wind frame) to its area-mean normal velocity on the disk
 * and its odd Galerkin coefficients of harmonics m <= GROUND_MAX_M, are tabulated at build time over the clearance
 * c = h - sin(tilt) (4-point cubic in ln c) and the tilt (4-point cubic in tau = ln(1 + tilt/a_i)/ln(1 + tilt_max/a_i),
 * a_i = c_i + GROUND_TILT_OFFSET, on each clearance row c_i), for a normal tilted toward +x; the tilt azimuth phi is a
 * rotation of the harmonic pairs: dg = S(-phi) M S(phi) g.  The interpolated map is cached while (c, tilt) stay the
 * same. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model_internal.h"

#if GROUND
/* the hub-axes normal in the wind frame and the validated geometry (inflow_core.ground.ground_geometry after
 * normal_hub_to_rotor): a height > 0, a unit normal (to GROUND_UNIT_TOLERANCE, then normalised) within
 * GROUND_MAX_TILT of the shaft, the disk's lowest point raised to GROUND_MIN_CLEARANCE (counted), the fade weight */
int ground_geometry(const ModelData *m, double beta, GroundGeom *g, char *msg, int len)
{
    double h = m->ground_height / m->radius, a = m->ground_normal[0], b = m->rotation_sense * m->ground_normal[1];
    double cb = cos(beta), sb = sin(beta), nx, ny, nz, length, lateral;
    g->active = 0;
    g->clamped = 0;
    if (!(h > 0.0) || !isfinite(h)) {
        snprintf(msg, len, "ground_height = %g m must be finite and > 0 (the hub above the ground)", m->ground_height);
        return -1;
    }
    nx = a * cb + b * sb;
    ny = -a * sb + b * cb;
    nz = m->ground_normal[2];
    length = sqrt(nx * nx + ny * ny + nz * nz);
    if (!(fabs(length - 1.0) <= GROUND_UNIT_TOLERANCE)) {
        snprintf(msg, len, "ground_normal (%g, %g, %g) must have unit length (to %g), got length %.17g",
                 m->ground_normal[0], m->ground_normal[1], m->ground_normal[2], GROUND_UNIT_TOLERANCE, length);
        return -1;
    }
    if (length != 1.0) { nx = nx / length; ny = ny / length; nz = nz / length; }
    if (nz < GROUND_COS_MAX_TILT) {
        snprintf(msg, len, "ground_normal (%g, %g, %g) is %.3g deg from the shaft (hub z, toward the ground); "
                 "allowed up to %g deg", m->ground_normal[0], m->ground_normal[1], m->ground_normal[2],
                 acos(fmax(-1.0, fmin(1.0, nz))) * 180.0 / PI, GROUND_MAX_TILT * 180.0 / PI);
        return -1;
    }
    lateral = hypot(nx, ny);   /* the largest n.q over the disk */
    if (h - lateral < GROUND_MIN_CLEARANCE) { h = GROUND_MIN_CLEARANCE + lateral; g->clamped = 1; }
    g->h = h;
    g->n[0] = nx; g->n[1] = ny; g->n[2] = nz;
    g->weight = 1.0 - c1_ramp((h - GROUND_TAPER0) / (GROUND_TAPER1 - GROUND_TAPER0));
    g->active = g->weight > 0.0;
    g->tilt = atan2(lateral, nz);
    g->phi = lateral > 0.0 ? atan2(ny, nx) : 0.0;
    g->c = fmin(fmax(h - lateral, GROUND_MIN_CLEARANCE), GROUND_CLEARANCE_MAX);
    return 0;
}

static void lagrange4(double x, int first, double *w)
{
    int j, k;
    for (j = 0; j < 4; j++) {
        double v = 1.0;
        for (k = 0; k < 4; k++)
            if (k != j) v *= (x - (double)(first + k)) / ((double)(first + j) - (double)(first + k));
        w[j] = v;
    }
}

/* the 4-point cubic at t (in node spacings from node 0) of count nodes: its first node and weights */
static int stencil(double t, int count, double *w)
{
    int i = (int)floor(t) - 1;
    if (i < 0) i = 0;
    if (i > count - 4) i = count - 4;
    lagrange4(t, i, w);
    return i;
}

/* the map at (c, tilt), phi = 0, weight 1: [mean row on g_c | dg_c rows on g_c | dg_s rows on g_s]; the tilt stencil
 * on each clearance row in that row's tau */
static const double *ground_interpolate(ModelData *m, double c, double tilt)
{
    double wu[4], wt[4];
    int i, j, a, b, e;
    if (m->ground_valid && m->ground_key[0] == c && m->ground_key[1] == tilt) return m->ground_maps;
    {
        double lo = log(GROUND_MIN_CLEARANCE), hi = log(GROUND_CLEARANCE_MAX);
        i = stencil((log(c) - lo) / ((hi - lo) / (G_NU - 1)), G_NU, wu);
    }
    for (e = 0; e < G_ENTRIES; e++) m->ground_maps[e] = 0.0;
    for (a = 0; a < 4; a++) {
        j = stencil(log1p(tilt / (T_GROUND_C[i + a] + GROUND_TILT_OFFSET)) / T_GROUND_TDEN[i + a] * (G_NT - 1), G_NT,
                    wt);
        for (b = 0; b < 4; b++) {
            const double *node = T_GROUND + ((size_t)(i + a) * G_NT + (size_t)(j + b)) * G_ENTRIES;
            double w = wu[a] * wt[b];
            for (e = 0; e < G_ENTRIES; e++) m->ground_maps[e] = m->ground_maps[e] + w * node[e];
        }
    }
    m->ground_key[0] = c;
    m->ground_key[1] = tilt;
    m->ground_valid = 1;
    return m->ground_maps;
}

/* the image's mean normal velocity on the disk for the products nh (wind frame) */
double ground_mean(ModelData *m, const GroundGeom *g, const double *nh)
{
    double x[N_ALL];
    const double *maps;
    if (!g->active) return 0.0;
    maps = ground_interpolate(m, g->c, g->tilt);
    if (g->phi != 0.0) { rotate_states(nh, x, g->phi); nh = x; }
    return dot4(N_C, maps, nh) * g->weight;
}

/* the image's terms: dg (N_ALL, wind frame, zero outside the tabulated rows) and the mean */
double ground_terms(ModelData *m, const GroundGeom *g, const double *nh, double *dg)
{
    double x[N_ALL], d[N_ALL], mean;
    const double *maps, *rows;
    int r;
    memset(dg, 0, sizeof(double) * N_ALL);
    if (!g->active) return 0.0;
    maps = ground_interpolate(m, g->c, g->tilt);
    if (g->phi != 0.0) { rotate_states(nh, x, g->phi); nh = x; }
    memset(d, 0, sizeof(d));
    rows = maps + N_C;
    for (r = 0; r < G_RC; r++) d[T_GROUND_ROWS_C[r]] = dot4(N_C, rows + (size_t)r * N_C, nh);
    rows += (size_t)G_RC * N_C;
    for (r = 0; r < G_RS; r++) d[N_C + T_GROUND_ROWS_S[r]] = dot4(N_S, rows + (size_t)r * N_S, nh + N_C);
    mean = dot4(N_C, maps, nh);
    if (g->phi != 0.0) rotate_states(d, dg, -g->phi);
    else memcpy(dg, d, sizeof(d));
    for (r = 0; r < N_ALL; r++) dg[r] = dg[r] * g->weight;
    return mean * g->weight;
}
#endif
