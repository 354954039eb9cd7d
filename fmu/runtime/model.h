/* rotor-inflow FMU: the finite-state inflow model in C (no FMI here; the FMI glue is in fmi2.c / fmi3.c).
 *
 * The same equations and scheme as the numpy core (inflow_core.model, stepper, outputs; docs/theory.md §2.6, 4.4, 12):
 * NH states per set, SDIRK2 in W = L^-1 M_NH alpha with the stage tables reused and refined between refreshes,
 * midpoint-extrapolated mean inflow on the odd projection.
 * Sizes and tables come from the generated config.h and model_data.c.  All state lives in ModelInstance. */
#ifndef ROTOR_INFLOW_MODEL_H
#define ROTOR_INFLOW_MODEL_H

#include <stddef.h>

#include "config.h"
#if ROTOR
#include "rotor_blades.h"
#endif

#define N_MAX (N_C > N_S ? N_C : N_S)
#define PAD8(n) (((n) + 7) / 8 * 8)   /* whole blocks of 8 lanes */
#define K_STRIDE(n) PAD8((n) + 1)        /* row stride of stage_k for a set of n states */
#define P_STRIDE(n) PAD8(n)              /* row stride of stage_p */

typedef struct {
    /* inputs (SI, hub frame: x nose, y right, z down the shaft) */
    double rotor_speed, air_density, freestream[3], thrust, roll_moment, pitch_moment;
    double tau_in[N_TAU > 0 ? N_TAU : 1];   /* optional loads tau (docs/theory.md §2.3) of the odd states, rotor azimuth */
    double blade_force[NB > 0 ? NB * NR : 1], blade_azimuth;   /* optional running loads [N/m] (blade.c) */
#if GROUND
    double ground_height, ground_normal[3];   /* hub above the ground plane [m]; its unit normal, hub axes (ground.c) */
#endif
    /* parameters */
    double radius, rotation_sense, blade_radii[NR > 0 ? NR : 1];
    double vrs_model;   /* the mass-flow law: 0 momentum theory, 1 Johnson's baseline, 2 with the vortex-ring increment */
    /* the blade loads' projection rows (1/2) phi(r_j) dr_j / pi_m per tau element, at the blade_radii (blade.c) */
    double blade_rows[NR > 0 ? N_TAU * NR : 1];
    /* states (wind frame of docs/conventions.md, model orientation) */
    double nh[N_C + N_S];  /* M_NH alpha per set: what a step advances (alpha = M_NH^-1 nh is never needed: docs/theory.md §12) */
    double lambda_m, lambda_prev, h_prev;
    int has_prev;
    double row[N_CO], drow[N_CO], row_x;  /* mean-inflow row e0^T L_oo^-1 and its X-derivative */
    int have_row;
    double beta;           /* wind azimuth of the states [rad] */
#if GROUND
    /* the image's mean normal velocity on the disk at this state and at the previous one under the same ground (the
     * midpoint extrapolation of the mass flow), and its odd Galerkin coefficients (wind frame, for the outputs and
     * the rotor FMU's blades) when the last step had a ground (ground_on) */
    double lambda_g, lambda_g_prev, ground_dg[N_C + N_S];
    int has_g_prev, ground_on;
#endif
    long steps;
    long clamp_count;
    /* last evaluation */
    double skew, skew_x, v_t, v_m, mu, lambda_f;   /* skew_x = X = tan(skew/2) */
    /* outputs */
    double lambda_0, lambda_1c, lambda_1s;
    double disk_w[N_GRID];
    double probe_uvw[3 * N_PROBE];
    /* the wake probes' adjoint terms (wake_tables.py): the last step's loads, hub axes of the model orientation */
    double tau_hub[N_C + N_S];
    long hist_count;       /* wake samples stored */
    double since_sample;   /* time from the newest wake sample to the current state [s] */
#if ROTOR
    /* the rotor FMU (rotor.c): its inputs (hub frame, SI), the blades' state, and its outputs; the hub loads are
     * means over the last communication step, the flapping at its end */
    double theta[3], speed_of_sound, hub_rate[3], hub_rate_dot[3], hub_accel[3], trim_revolutions, trim_tolerance;
    RotorBladeState blades;
    double hub_force[3], hub_moment[3], shaft_torque, shaft_power, thrust_coefficient;
    double flap_angle[ROTOR_NB], lag_angle[ROTOR_NB], flap_mbc[3], blade1_azimuth, trim_residual;
    double sum_force[3], sum_moment[3], sum_torque, sum_ct;   /* over the communication step's internal steps */
    long sum_count;
#endif
    /* the wake history (N_WAKE > 0), last: hub-frame states and hub-model loads every WAKE_SAMPLE_S seconds (a
     * sample inside an internal step is interpolated linearly in time between its ends).
     * A failed doStep restores the MODEL_PREFIX bytes before it (the samples its good steps wrote stay unread
     * unless a delay reaches back the whole history: FMI asks for a reset or a set state after an error anyway) */
    double hist_x[WAKE_LEVELS * (N_C + N_S)], hist_tau[WAKE_LEVELS * (N_C + N_S)];
    /* the transposed influence matrices L(X)^T per set of the last refresh, for the wake's adjoint (which takes L by
     * columns): used only where l_cache_x equals
     * the outputs' X (L is a function of X alone), so a stale cache after a failed doStep is never used wrongly */
    double l_cache_c[N_C * N_C], l_cache_s[(N_S > 0 ? N_S : 1) * (N_S > 0 ? N_S : 1)], l_cache_x;
    int l_cache_valid;
    /* per set, products with the inverse of the stage matrix A = L + gamma h D V at the coefficients stage_key =
     * (X, V_T, V_m, h), refreshed every STAGE_REFRESH steps or when they move by more than STAGE_MAX_CHANGE
     * (inflow_core.stepper) (stage.c: stage_apply).  Row j of stage_k: K[:, j] with
     * K = D A^-1, then a[j] with a = A^-T e_01 (at stride K_STRIDE(n)); row j of stage_p: P[:, j] with
     * P = L'(X) A^-1 (at stride P_STRIDE(n)); the rest zero.  stage_d01: column (0, 1) of D (zero for the sine set).
     * Outside MODEL_PREFIX (a failed doStep keeps the newer tables, consistent with their key) */
    double stage_k[2][N_MAX * K_STRIDE(N_MAX)], stage_p[2][N_MAX * P_STRIDE(N_MAX)];
    double stage_d01[2][N_MAX], stage_key[4];
    int stage_valid;
    /* the LU of each set's stage matrix (row major), and whether its tables are still to be solved: a refresh
     * factorises and leaves the tables' right-hand sides in stage_k and stage_p; the next steps solve them, one set
     * each, and solve that set's stages through the LU meanwhile (model.c: make_pending_tables) */
    double stage_lu[2][N_MAX * N_MAX];
    int stage_piv[2][N_MAX], stage_pending[2];
#if GROUND
    /* the ground maps interpolated at ground_key = (clearance, tilt) (ground.c; a cache, a function of its key) */
    double ground_maps[G_ENTRIES], ground_key[2];
    int ground_valid;
#endif
    /* cos and sin of -m beta for the outputs' rotation to the hub, at beta = out_trig_beta (a cache) */
    double out_cm[M_MAX + 1], out_sm[M_MAX + 1], out_trig_beta;
    int out_trig_valid;
} ModelData;

#define MODEL_PREFIX offsetof(ModelData, hist_x)

/* returns 0 on success, or a negative code; msg gets a message naming the value */
int model_check_inputs(const ModelData *m, char *msg, int len);
int model_initialize(ModelData *m, char *msg, int len);   /* steady state of the current inputs */
int model_step(ModelData *m, double dt, char *msg, int len);
/* the same with extra loads: N_TAU values in the tau input's order and frame (the rotor's own azimuth, hub-fixed),
 * added to the inputs' (the rotor FMU's blade loads, rotor.c) */
int model_initialize_loads(ModelData *m, const double *extra, char *msg, int len);
int model_step_loads(ModelData *m, double dt, const double *extra, char *msg, int len);
void model_outputs(ModelData *m);
void model_reset(ModelData *m);
void model_defaults(ModelData *m);   /* the inputs' and parameters' start values (the variable table's) */
/* the Float64 variable behind a value reference (not time): count of values, writable 0 (output), 1 (input),
 * 2 (parameter); scalar_arrays: the disk grid as scalars VR_DISK_INFLOW + i (FMI 2) or one array (FMI 3) */
double *model_variable(ModelData *m, unsigned vr, int scalar_arrays, size_t *count, int *writable);

#endif
