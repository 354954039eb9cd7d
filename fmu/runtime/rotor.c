/* rotor-inflow rotor FMU: the blades and the inflow coupled in every internal step (see rotor.h), the C twin of
 * rotor_inflow_fmu.rotor_reference.ReferenceRotorFmu.
 *
 * One internal step of length dt: the inflow's harmonics at the element radii from the states at the step's start
 * (w(r_e, psi) = sum_m [A_m cos m psi + B_m sin m psi], the on-disk field itself, fmu/rotor_tables.py), the blades'
 * Heun sub-steps over dt with it (rotor_blades.c), their loads' tau (the trapezoid of every evaluation's
 * projection) and the inflow's own internal step over the same dt with that tau (model_step_loads).  No frame lag
 * and no averaging window beyond the step: the inflow the blades see lags the loads by one internal step. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "rotor.h"
#include "model_internal.h"

#if ROTOR
/* the rotor, from the generated tables (fmu/rotor_tables.py) */
static const RotorConst RC = {
    .blades = ROTOR_NB, .elements = ROTOR_NE, .hub_kind = ROTOR_HUB_KIND, .has_lag = ROTOR_HAS_LAG,
    .sense = ROTOR_SENSE, .radius_m = ROTOR_RADIUS,
    .r_m = T_ROTOR_R, .span_m = T_ROTOR_SPAN, .chord_m = T_ROTOR_CHORD, .twist_rad = T_ROTOR_TWIST,
    .n_alpha = ROTOR_N_ALPHA, .n_mach = ROTOR_N_MACH, .alpha_rad = T_AF_ALPHA, .mach = T_AF_MACH,
    .cl = T_AF_CL, .cd = T_AF_CD, .cm = T_AF_CM,
    .n_alpha_buckets = ROTOR_N_ALPHA_BUCKETS, .alpha_buckets = T_AF_BUCKETS,
    .body_mass_kg = ROTOR_BODY_MASS, .body_s_kgm = ROTOR_BODY_S, .body_i_kgm2 = ROTOR_BODY_I,
    .hinge_offset_m = ROTOR_HINGE, .lag_link_m = ROTOR_LAG_LINK, .undersling_m = ROTOR_UNDERSLING,
    .precone_rad = ROTOR_PRECONE, .tan_delta3 = ROTOR_TAN_DELTA3, .flap_spring_nm_rad = ROTOR_FLAP_SPRING,
    .lag_spring_nm_rad = ROTOR_LAG_SPRING, .lag_damper_nms_rad = ROTOR_LAG_DAMPER,
    .max_substep_rad = ROTOR_MAX_SUBSTEP,
    .n_cos = N_C, .n_sin = N_S, .m_max = M_MAX, .inflow_cos = T_ELEM_GC, .inflow_sin = T_ELEM_GS,
    .m_cos = T_M_C, .m_sin = T_M_S,
    .n_tau = N_TAU, .n_tau_cos = N_CO, .tau_rows = T_ELEM_TAU, .tau_m = T_TAU_M,
};

#define N_HARM ((M_MAX + 1) * ROTOR_NE)

void rotor_defaults(ModelData *m)
{
    m->radius = ROTOR_RADIUS;
    m->rotation_sense = ROTOR_SENSE;
    rotor_blades_reset(&RC, &m->blades);
}

static void blade_inputs(const ModelData *m, RotorBladeInputs *in)
{
    int k;
    in->omega = m->rotor_speed;
    in->rho = m->air_density;
    in->sound_speed = m->speed_of_sound;
    for (k = 0; k < 3; k++) {
        in->v_air[k] = m->freestream[k];
        in->rate[k] = m->hub_rate[k];
        in->rate_dot[k] = m->hub_rate_dot[k];
        in->accel[k] = m->hub_accel[k];
        in->theta[k] = m->theta[k];
    }
}

/* the inputs and parameters: the table's ranges (model_check_inputs) and what they cannot say */
static int check_inputs(const ModelData *m, char *msg, int len)
{
    if (model_check_inputs(m, msg, len)) return -1;
    if (m->speed_of_sound <= 0) {
        snprintf(msg, len, "speed_of_sound = %g m/s must be > 0", m->speed_of_sound);
        return -1;
    }
    if (m->trim_revolutions != floor(m->trim_revolutions)) {
        snprintf(msg, len, "trim_revolutions = %g must be a whole number", m->trim_revolutions);
        return -1;
    }
    return 0;
}

int rotor_check(const ModelData *m, char *msg, int len)
{
    int k;
    if (rotor_blades_check(&RC, msg, len)) return -1;
    if (check_inputs(m, msg, len)) return -1;
    if (!isfinite(m->blades.psi)) { snprintf(msg, len, "the blades' azimuth is not finite"); return -1; }
    for (k = 0; k < ROTOR_NB; k++)
        if (!isfinite(m->blades.beta[k]) || !isfinite(m->blades.beta_dot[k]) || !isfinite(m->blades.zeta[k])
            || !isfinite(m->blades.zeta_dot[k])) {
            snprintf(msg, len, "the state of blade %d is not finite", k + 1);
            return -1;
        }
    return 0;
}

/* the end-of-step outputs of a blade step */
static void take_flapping(ModelData *m, const RotorBladeLoads *out)
{
    int k;
    for (k = 0; k < ROTOR_NB; k++) { m->flap_angle[k] = out->flap[k]; m->lag_angle[k] = out->lag[k]; }
    for (k = 0; k < 3; k++) m->flap_mbc[k] = out->mbc[k];
    m->blade1_azimuth = out->psi;
}

/* one coupled internal step (the file's comment); the instance changes only if both parts succeed */
static int coupled_step(ModelData *m, double dt, RotorBladeLoads *out, char *msg, int len)
{
    double hub[N_ALL], w_cos[N_HARM], w_sin[N_HARM], tau[N_TAU];
    RotorBladeInputs in;
    RotorBladeState st = m->blades;
    if (check_inputs(m, msg, len)) return -1;
    rotate_states(m->nh, hub, -m->beta);   /* M_NH alpha, wind frame -> the rotor's own azimuth, hub-fixed */
    rotor_inflow_harmonics(&RC, hub, m->rotor_speed * m->radius, w_cos, w_sin);
#if GROUND
    if (m->ground_on) {   /* the ground's image at the elements: its odd shapes of m <= GROUND_MAX_M (ground_tables) */
        double dg_hub[N_ALL];
        int r, e;
        rotate_states(m->ground_dg, dg_hub, -m->beta);
        for (r = 0; r < G_RC + G_RS; r++) {
            int slot = T_GROUND_SLOT[r];
            double c = dg_hub[slot] * (m->rotor_speed * m->radius);
            double *w = (slot < N_C ? w_cos : w_sin) + T_GROUND_M[r] * ROTOR_NE;
            for (e = 0; e < ROTOR_NE; e++) w[e] += c * T_GROUND_ELEM[r * ROTOR_NE + e];
        }
    }
#endif
    blade_inputs(m, &in);
    if (rotor_blades_step(&RC, &st, &in, dt, w_cos, w_sin, out, tau, msg, len)) return -1;
    if (model_step_loads(m, dt, tau, msg, len)) return -1;
    m->blades = st;
    m->clamp_count += out->mach_clamps;   /* a section's Mach beyond the airfoil table, held at its end */
    take_flapping(m, out);
    return 0;
}

void rotor_begin(ModelData *m)
{
    memset(m->sum_force, 0, sizeof(m->sum_force));
    memset(m->sum_moment, 0, sizeof(m->sum_moment));
    m->sum_torque = m->sum_ct = 0.0;
    m->sum_count = 0;
}

int rotor_step(ModelData *m, double dt, char *msg, int len)
{
    RotorBladeLoads out;
    int k;
    if (coupled_step(m, dt, &out, msg, len)) return -1;
    for (k = 0; k < 3; k++) { m->sum_force[k] += out.force[k]; m->sum_moment[k] += out.moment[k]; }
    m->sum_torque += out.torque;
    m->sum_ct += out.ct;
    m->sum_count++;
    return 0;
}

/* the means over the communication step's equal internal steps */
void rotor_end(ModelData *m)
{
    double n = (double)(m->sum_count > 0 ? m->sum_count : 1);
    int k;
    for (k = 0; k < 3; k++) { m->hub_force[k] = m->sum_force[k] / n; m->hub_moment[k] = m->sum_moment[k] / n; }
    m->shaft_torque = m->sum_torque / n;
    m->shaft_power = m->shaft_torque * m->rotor_speed;
    m->thrust_coefficient = m->sum_ct / n;
    m->trim_residual = 0.0;
}

/* ---- initialisation: the periodic steady state, marched with the body frozen (at most trim_revolutions, until
 * a revolution changes the blade states and the lambda's by at most trim_tolerance) ---- */

int rotor_initialize(ModelData *m, char *msg, int len)
{
    RotorBladeState start;
    double rev_s, dt, lam[3], change;
    long steps, k;
    int rev;
    if (rotor_check(m, msg, len)) return -1;
    rotor_blades_reset(&RC, &m->blades);
    if (model_initialize_loads(m, NULL, msg, len)) return -1;
    rev_s = 2.0 * PI / m->rotor_speed;
    steps = (long)ceil(rev_s / FIXED_STEP - 1e-9);   /* one revolution in equal internal steps of at most h */
    dt = rev_s / (double)steps;
    rotor_begin(m);
    change = HUGE_VAL;
    for (rev = 0; rev < (int)m->trim_revolutions; rev++) {
        start = m->blades;
        lam[0] = m->lambda_0; lam[1] = m->lambda_1c; lam[2] = m->lambda_1s;
        rotor_begin(m);
        for (k = 0; k < steps; k++)
            if (rotor_step(m, dt, msg, len)) return -1;
        model_outputs(m);
        change = rotor_blades_change(&RC, &start, &m->blades, m->rotor_speed);
        change = fmax(change, fabs(m->lambda_0 - lam[0]));
        change = fmax(change, fabs(m->lambda_1c - lam[1]));
        change = fmax(change, fabs(m->lambda_1s - lam[2]));
        if (change <= m->trim_tolerance) break;
    }
    rotor_end(m);
    m->trim_residual = change;
    /* the march's clock is not the run's: the inflow starts its step count and its clamps afresh */
    m->clamp_count = 0;
    return 0;
}
#endif
