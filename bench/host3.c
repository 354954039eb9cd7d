/* A minimal FMI 3.0 co-simulation host with no Python: dlopen the binary, run a scripted manoeuvre, print the
 * outputs as round-trip decimals (one line per communication point), and time fmi3DoStep.
 * usage: host3 BINARY TOKEN N_STEPS COMM_STEP [--time] [--rotor]
 * --rotor: the rotor FMU (fmu build --rotor): blade pitch instead of thrust and moments, the hub loads printed too
 * --ground H: an FMU built with the ground (FmuSpec.ground): the hub H m above level ground, held (the maps cached)
 * --ground-ramp H: the same, the hub rising from H at 2 m/s (new maps every step: a takeoff) */
#include <dlfcn.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi3FunctionTypes.h"

#define LOAD(name) name##TYPE *name = (name##TYPE *)dlsym(lib, #name); if (!name) { fprintf(stderr, "missing %s\n", #name); return 2; }

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env; (void)category;
    fprintf(stderr, "[%d] %s\n", (int)status, message);
}

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec * 1e9 + ts.tv_nsec;
}

static int cmp(const void *a, const void *b) { double x = *(const double *)a, y = *(const double *)b; return (x > y) - (x < y); }

int main(int argc, char **argv)
{
    void *lib;
    fmi3Instance inst;
    long n, k, n_steps;
    double h, *times;
    int timing = 0, rotor = 0, n_out, ground = 0, ground_ramp = 0;
    double ground_m = 0.0;
    /* the inflow FMU's inputs (rotor speed, density, free stream, thrust, moments) and outputs (the lambda's, flow);
     * the rotor FMU's: theta_0, theta_1c, theta_1s in place of thrust and moments, and the hub loads, torque and
     * power after the inflow's outputs */
    const fmi3ValueReference in_vr[] = {1, 2, 3, 4, 5, 6, 7, 8};
    const fmi3ValueReference in_vr_rotor[] = {1, 2, 3, 4, 5, 1000, 1001, 1002};
    const fmi3ValueReference out_vr[] = {20, 21, 22, 23, 24, 25, 1100, 1101, 1102, 1103, 1104, 1105, 1106, 1107};
    if (argc < 5) { fprintf(stderr, "usage: host3 BINARY TOKEN N_STEPS COMM_STEP [--time] [--rotor]\n"); return 2; }
    n_steps = atol(argv[3]);
    h = atof(argv[4]);
    for (k = 5; k < argc; k++) {
        if (strcmp(argv[k], "--time") == 0) timing = 1;
        else if (strcmp(argv[k], "--rotor") == 0) rotor = 1;
        else if ((strcmp(argv[k], "--ground") == 0 || strcmp(argv[k], "--ground-ramp") == 0) && k + 1 < argc) {
            ground_ramp = strcmp(argv[k], "--ground-ramp") == 0;
            ground_m = atof(argv[++k]);
            ground = 1;
        }
        else { fprintf(stderr, "unknown option %s\n", argv[k]); return 2; }
    }
    n_out = rotor ? 14 : 6;
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen: %s\n", dlerror()); return 2; }
    {
        LOAD(fmi3InstantiateCoSimulation) LOAD(fmi3EnterInitializationMode) LOAD(fmi3ExitInitializationMode)
        LOAD(fmi3SetFloat64) LOAD(fmi3GetFloat64) LOAD(fmi3DoStep) LOAD(fmi3Terminate) LOAD(fmi3FreeInstance)
        inst = fmi3InstantiateCoSimulation("host", argv[2], NULL, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0,
                                           NULL, logger, NULL);
        if (!inst) return 3;
        times = (double *)malloc(sizeof(double) * (size_t)(n_steps > 0 ? n_steps : 1));
        if (fmi3EnterInitializationMode(inst, fmi3False, 0.0, 0.0, fmi3False, 0.0) != fmi3OK) return 4;
        for (k = 0; k <= n_steps; k++) {
            double t = k * h, speed = fmin(fmax(t - 1.0, 0.0) / 2.0, 1.0) * 0.3 * 33.93 * 7.315;
            double beta = 10.0 * 3.14159265358979323846 / 180.0 * sin(0.5 * t);
            double in[8] = {33.93 * (1 + 0.02 * sin(0.3 * t)), 1.2, -speed * cos(beta), -speed * sin(beta),
                            t > 3 ? -6.0 : 0.0, 40000.0 + (t > 2.5 && t < 3.0 ? 5000.0 : 0.0), 2000 * sin(t),
                            -3000 + 1000 * cos(0.7 * t)};
            double out[14];
            if (rotor) {   /* untrimmed blades: to 20 m/s (mu = 0.09) only; collective (the AH-1S hovers at about
                            * 0.28 rad), cyclic [rad] */
                double slow = fmin(fmax(t - 1.0, 0.0) / 2.0, 1.0) * 20.0;
                in[2] = -slow * cos(beta);
                in[3] = -slow * sin(beta);
                in[5] = 0.3 + 0.02 * sin(t);
                in[6] = 0.02 * sin(0.7 * t);
                in[7] = -0.03 * cos(0.5 * t);
            }
            if (fmi3SetFloat64(inst, rotor ? in_vr_rotor : in_vr, 8, in, 8) != fmi3OK) return 5;
            if (ground) {   /* VR 13: ground_height (fmu/variables.py) */
                const fmi3ValueReference vr_ground = 13;
                double height = ground_m + (ground_ramp ? 2.0 * t : 0.0);
                if (fmi3SetFloat64(inst, &vr_ground, 1, &height, 1) != fmi3OK) return 5;
            }
            if (k == 0) { if (fmi3ExitInitializationMode(inst) != fmi3OK) return 6; continue; }
            {
                double t0 = now_ns();
                fmi3Boolean ev, term, early;
                fmi3Float64 last;
                if (fmi3DoStep(inst, (k - 1) * h, h, fmi3True, &ev, &term, &early, &last) != fmi3OK) return 7;
                times[k - 1] = now_ns() - t0;
            }
            if (fmi3GetFloat64(inst, out_vr, (size_t)n_out, out, (size_t)n_out) != fmi3OK) return 8;
            if (!timing) {
                for (n = 0; n < n_out; n++) printf(n ? " %.17g" : "%.17g", out[n]);
                printf("\n");
            }
        }
        if (timing) {
            qsort(times, (size_t)n_steps, sizeof(double), cmp);
            printf("median_ns %.1f p99_ns %.1f\n", times[n_steps / 2], times[(long)(0.99 * (n_steps - 1))]);
        }
        fmi3Terminate(inst);
        fmi3FreeInstance(inst);
        free(times);
    }
    dlclose(lib);
    return 0;
}
