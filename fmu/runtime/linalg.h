/* rotor-inflow FMU: the vector kernels every step streams (model.c, stage.c), inlined where the sizes are
 * compile-time constants; not part of the FMI interface. */
#ifndef ROTOR_INFLOW_LINALG_H
#define ROTOR_INFLOW_LINALG_H

#include "model_internal.h"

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

#endif
