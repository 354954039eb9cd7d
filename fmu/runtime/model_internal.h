/* rotor-inflow FMU: what model.c and wake.c share (not part of the FMI interface; hidden at link time). */
#ifndef ROTOR_INFLOW_MODEL_INTERNAL_H
#define ROTOR_INFLOW_MODEL_INTERNAL_H

#include "model.h"

#define N_ALL (N_C + N_S)
#define N_FIELD (N_OUT - N_GRID)          /* the probes on and above the disk */
#define MAP_NH_W PAD8(N_OUT)               /* row widths of T_MAP_NH and T_MAP_FIELD (generate.tables) */
#define MAP_FIELD_W (N_FIELD > 0 ? PAD8(3 * N_FIELD) : 8)
#define PI 3.14159265358979323846

/* a matrix's exact nonzeros in compressed sparse rows (generate._csr) */
typedef struct {
    const int *row, *col;
    const double *val;
} Sparse;

typedef struct {
    int n;
    const double *gamma, *s;
    Sparse d_sp;   /* D is 6 % filled (the step carries M_NH alpha: neither M_NH nor its inverse is needed) */
    const signed char *p1, *p2, *sign;
    int i01;
} SetTables;

/* the mass flow and skew of a step (docs/theory.md §2.6, 7.1-7.2): V_T, V_m, chi and X = tan(chi/2), floor uses */
typedef struct { double v_t, v_m, skew, x; int clamped; } Flow;

void set_tables(int k, SetTables *t);
/* momentum theory's mass flow (FiniteStateModel.rotor_flow) */
Flow model_rotor_flow(double lambda_m, double mu, double lambda_f);

/* vrs.c: Johnson's curve as a mass-flow law (inflow_core.vrs; model 1 baseline, 2 empirical) and its steady mean
 * inflow for C_T; the C1 ramp t^2 (3 - 2t) of the curve's and the ground's fades */
Flow vrs_flow(double lambda_m, double mu, double lambda_f, int model);
double vrs_steady_mean_inflow(double ct, double mu, double lambda_f, int model);
double c1_ramp(double t);

/* ground.c: a validated ground in the wind frame of azimuth beta (height [R], unit normal, fade weight, clearance
 * [R], tilt and tilt azimuth [rad], clamp uses); the image's mean and terms (docs/theory.md §7.5) */
typedef struct { double h, n[3], weight, c, tilt, phi; int clamped, active; } GroundGeom;
#if GROUND
int ground_geometry(const ModelData *m, double beta, GroundGeom *g, char *msg, int len);
double ground_mean(ModelData *m, const GroundGeom *g, const double *nh);
double ground_terms(ModelData *m, const GroundGeom *g, const double *nh, double *dg);
#endif
void influence(const SetTables *t, double x, double *L, int derivative);
void matvec(int n, const double *a, const double *x, double *y);
/* y = A x for a sparse A of n rows; x and y must not overlap */
void spmv(int n, const Sparse *a, const double *x, double *y);
/* linalg.c: the dot product with four partial sums; LU with partial pivoting (0 or the 1-based zero pivot) and
 * its solves; the column sums of linalg.h with sizes known only at run time */
double dot4(int n, const double *a, const double *x);
int lu_factor(int n, double *a, int *piv);
void lu_solve(int n, const double *lu, const int *piv, double *b);
void lu_solve_transposed(int n, const double *lu, const int *piv, double *b);
void colsum_rt(int rows, int width, int stride, const double *z, const double *x, double *y);

/* stage.c: the stage tables at a refresh (factorise), the pending tables' solves (make_pending_tables), and one
 * SDIRK2 step of set k (advance_set) */
int factorise(ModelData *m, const Flow *f, double h, const double *key, double *l_cos, char *msg, int len);
void make_pending_tables(ModelData *m);
void advance_set(const ModelData *m, int k, const SetTables *t, const double *tau, const Flow *f, double h,
                 double dx, int exact, double *nh_new);
/* the same field seen from an azimuth origin moved by delta (psi' = psi + delta) */
void rotate_states(const double *in, double *out, double delta);
/* the MD weight of the blend at a hub point (x, y) with spheroidal eta (docs/theory.md §4.5); cb, sb: cos and sin of the
 * wind azimuth m->beta, computed once per output evaluation by the caller */
double md_weight(const ModelData *m, double x, double y, double eta, double sin_chi, double cb, double sb);

/* blade.c: the blade_normal_force input: its projection rows at the blade_radii (at initialisation), and its
 * loads added to the given tau (the rotor's own azimuth, hub-fixed: the tau input's frame) */
int blade_prepare(ModelData *m, char *msg, int len);
void blade_tau(const ModelData *m, double *tau_given);

/* wake.c: the wake probes below the disk (rotor_inflow_fmu.wake_tables) */
void wake_push(ModelData *m, const double *hub_x, const double *tau_hub);   /* one sample */
void wake_fill(ModelData *m);
void wake_hub_states(const ModelData *m, double *hub);   /* the current M_NH alpha in the hub frame */
#if N_WAKE > 0
/* hub_nh: M_NH alpha in the hub frame (y mirrored for a clockwise rotor), as the output maps take it */
void wake_outputs(ModelData *m, const double *hub_nh, double scale);
#endif

#endif
