/* rotor-inflow FMU: dense and sparse linear algebra of the runtime (LU with partial pivoting and its solves,
 * products); the streamed kernels are in linalg.h. */
#include <math.h>
#include <string.h>

#include "linalg.h"

/* the dot product of a row and a vector with four partial sums (the triangular solves' inner loops: one serial
 * sum would wait on the latency of every addition) */
double dot4(int n, const double *a, const double *x)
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

/* colsum with sizes known only at run time (the LU path: two steps in STAGE_REFRESH at most) */
void colsum_rt(int rows, int width, int stride, const double *z, const double *x, double *y)
{
    colsum(rows, width, stride, z, x, y);
}

/* LU with partial pivoting, row major, in place; returns 0 or the 1-based index of a zero pivot.
 * Right-looking in panels of LU_NB columns: the trailing rows get the panel's LU_NB rank-1 updates in one pass
 * (each element is loaded and stored once per panel instead of once per column), applied one after the other,
 * so every element sees the same operations in the same order as the unblocked algorithm: the factors are the
 * same to the bit.  The trailing pass is what memory bandwidth limited (n = 74 fills the L1 cache). */
#define LU_NB 4
LANE_CLONES
int lu_factor(int n, double *a, int *piv)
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
void lu_solve(int n, const double *lu, const int *piv, double *b)
{
    int i;
    for (i = 0; i < n; i++) if (piv[i] != i) { double t = b[i]; b[i] = b[piv[i]]; b[piv[i]] = t; }
    for (i = 0; i < n; i++) b[i] -= dot4(i, lu + (size_t)i * n, b);   /* L y = P b, unit diagonal */
    for (i = n - 1; i >= 0; i--) b[i] = (b[i] - dot4(n - 1 - i, lu + (size_t)i * n + i + 1, b + i + 1)) / lu[(size_t)i * n + i];
}

/* solve A^T y = b from the LU of A */
void lu_solve_transposed(int n, const double *lu, const int *piv, double *b)
{
    int i, j;
    for (i = 0; i < n; i++) {  /* U^T z = b */
        for (j = 0; j < i; j++) b[i] -= lu[j * n + i] * b[j];
        b[i] /= lu[i * n + i];
    }
    for (i = n - 1; i >= 0; i--) for (j = i + 1; j < n; j++) b[i] -= lu[j * n + i] * b[j];  /* L^T */
    for (i = n - 1; i >= 0; i--) if (piv[i] != i) { double t = b[i]; b[i] = b[piv[i]]; b[piv[i]] = t; }
}

