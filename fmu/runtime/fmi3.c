/* rotor-inflow FMU: FMI 3.0 co-simulation glue (state machine, value references, logging, FMU state).
 * The model itself is in model.c; functions this FMU does not support are generated into fmi3_unsupported.c. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "model.h"

typedef enum { ST_INSTANTIATED, ST_INITIALIZATION, ST_STEP, ST_TERMINATED } Phase;

typedef struct {
    ModelData m;
    ModelData scratch;   /* doStep's backup and the initialisation preview: off the stack (the wake history) */
    Phase phase;
    double t0, h;
    long long n;   /* internal steps since t0: time = t0 + n h (no drift) */
    char name[128];
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int logging;
} Instance;

static void logf3(Instance *c, fmi3Status status, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    if (!c || !c->log) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    c->log(c->env, status, status == fmi3OK ? "logAll" : "logStatusError", buf);
}

static double current_time(const Instance *c) { return c->t0 + (double)c->n * c->h; }

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    Instance *c = (Instance *)instance;
    (void)nCategories; (void)categories;
    if (!c) return fmi3Error;
    c->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Instance *c;
    (void)resourcePath; (void)visible; (void)earlyReturnAllowed; (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables; (void)intermediateUpdate;
    if (!instantiationToken || strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                                   "wrong instantiation token: this binary was built for " INSTANTIATION_TOKEN);
        return NULL;
    }
    if (eventModeUsed) {
        if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "event mode is not supported");
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    snprintf(c->name, sizeof(c->name), "%s", instanceName ? instanceName : "rotor_inflow");
    c->env = instanceEnvironment;
    c->log = logMessage;
    c->logging = loggingOn;
    c->h = FIXED_STEP;
    c->m.radius = BUILD_RADIUS;
    c->m.rotation_sense = 1.0;
    c->m.rotor_speed = DEFAULT_ROTOR_SPEED;
    c->m.air_density = 1.225;
    model_reset(&c->m);
    c->phase = ST_INSTANTIATED;
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "model exchange is not supported");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible,
                                               fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName; (void)instantiationToken; (void)resourcePath; (void)visible; (void)loggingOn;
    (void)clockUpdate; (void)lockPreemption; (void)unlockPreemption;
    if (logMessage) logMessage(instanceEnvironment, fmi3Error, "logStatusError", "scheduled execution is not supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance instance) { free(instance); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    Instance *c = (Instance *)instance;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (!c) return fmi3Error;
    if (c->phase != ST_INSTANTIATED) { logf3(c, fmi3Error, "fmi3EnterInitializationMode called in the wrong state"); return fmi3Error; }
    if (!isfinite(startTime)) { logf3(c, fmi3Error, "startTime = %g is not finite", startTime); return fmi3Error; }
    c->t0 = startTime;
    c->n = 0;
    c->phase = ST_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    char msg[256];
    if (!c) return fmi3Error;
    if (c->phase != ST_INITIALIZATION) { logf3(c, fmi3Error, "fmi3ExitInitializationMode called in the wrong state"); return fmi3Error; }
    if (model_initialize(&c->m, msg, sizeof(msg))) { logf3(c, fmi3Error, "initialisation failed: %s", msg); return fmi3Error; }
    c->phase = ST_STEP;
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    if (!c || c->phase != ST_STEP) { logf3(c, fmi3Error, "fmi3EnterStepMode: not after initialisation"); return fmi3Error; }
    return fmi3OK;
}
fmi3Status fmi3EnterEventMode(fmi3Instance instance) { (void)instance; return fmi3Error; }

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    if (!c) return fmi3Error;
    if (c->phase != ST_STEP && c->phase != ST_INITIALIZATION) {
        logf3(c, fmi3Error, "fmi3Terminate called in the wrong state");
        return fmi3Error;
    }
    c->phase = ST_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    Instance *c = (Instance *)instance;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback log;
    int logging;
    char name[128];
    if (!c) return fmi3Error;
    env = c->env; log = c->log; logging = c->logging;
    memcpy(name, c->name, sizeof(name));
    memset(c, 0, sizeof(Instance));
    c->env = env; c->log = log; c->logging = logging;
    memcpy(c->name, name, sizeof(name));
    c->h = FIXED_STEP;
    c->m.radius = BUILD_RADIUS;
    c->m.rotation_sense = 1.0;
    c->m.rotor_speed = DEFAULT_ROTOR_SPEED;
    c->m.air_density = 1.225;
    model_reset(&c->m);
    c->phase = ST_INSTANTIATED;
    return fmi3OK;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint,
                      fmi3Float64 communicationStepSize, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    Instance *c = (Instance *)instance;
    double now, steps_f;
    long long k, steps;
    char msg[256];
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi3Error;
    if (eventHandlingNeeded) *eventHandlingNeeded = fmi3False;
    if (terminateSimulation) *terminateSimulation = fmi3False;
    if (earlyReturn) *earlyReturn = fmi3False;
    now = current_time(c);
    if (lastSuccessfulTime) *lastSuccessfulTime = now;
    if (c->phase != ST_STEP) { logf3(c, fmi3Error, "fmi3DoStep called in the wrong state"); return fmi3Error; }
    if (!(communicationStepSize > 0.0) || !isfinite(communicationStepSize)) {
        logf3(c, fmi3Error, "communicationStepSize = %g must be finite and > 0", communicationStepSize);
        return fmi3Error;
    }
    if (fabs(currentCommunicationPoint - now) > 1e-12 * fmax(1.0, fabs(now))) {
        logf3(c, fmi3Error, "currentCommunicationPoint = %.17g, expected %.17g", currentCommunicationPoint, now);
        return fmi3Error;
    }
    /* a fixed internal step: the communication step must be a whole number of them (to 1e-9 relative) */
    steps_f = communicationStepSize / c->h;
    if (steps_f > MAX_STEPS_PER_CALL) {
        logf3(c, fmi3Error, "communicationStepSize = %g s is %g internal steps; at most %g per call", communicationStepSize,
              steps_f, (double)MAX_STEPS_PER_CALL);
        return fmi3Error;
    }
    steps = llround(steps_f);
    if (steps < 1 || fabs(steps_f - (double)steps) > 1e-9 * fmax(1.0, steps_f)) {
        logf3(c, fmi3Error, "communicationStepSize = %.17g is not a multiple of the fixed internal step %.17g",
              communicationStepSize, c->h);
        return fmi3Error;
    }
    {
        /* a failed doStep leaves the instance as it was at the communication point (model.h: MODEL_PREFIX) */
        memcpy(&c->scratch, &c->m, MODEL_PREFIX);
        for (k = 0; k < steps; k++) {
            if (model_step(&c->m, c->h, msg, sizeof(msg))) {
                logf3(c, fmi3Error, "doStep at t = %.17g: %s", current_time(c) + (double)k * c->h, msg);
                memcpy(&c->m, &c->scratch, MODEL_PREFIX);
                return fmi3Error;
            }
        }
        c->n += steps;
    }
    model_outputs(&c->m);
    if (lastSuccessfulTime) *lastSuccessfulTime = current_time(c);
    return fmi3OK;
}

/* ---- variables ------------------------------------------------------------------------------------------ */
fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, fmi3Float64 values[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    ModelData *src;
    size_t i, k = 0;
    char msg[256];
    if (!c) return fmi3Error;
    src = &c->m;
    if (c->phase == ST_INITIALIZATION) {  /* the initial unknowns: the steady state of the inputs set so far */
        c->scratch = c->m;
        if (model_initialize(&c->scratch, msg, sizeof(msg)) == 0) src = &c->scratch;
    }
    for (i = 0; i < nValueReferences; i++) {
        size_t count, j;
        int w;
        double *p;
        if (valueReferences[i] == VR_TIME) {
            if (k >= nValues) return fmi3Error;
            values[k++] = current_time(c);
            continue;
        }
        p = model_variable(src, valueReferences[i], 0, &count, &w);
        if (!p) { logf3(c, fmi3Error, "unknown Float64 value reference %u", valueReferences[i]); return fmi3Error; }
        if (k + count > nValues) { logf3(c, fmi3Error, "values array too short (%zu)", nValues); return fmi3Error; }
        for (j = 0; j < count; j++) values[k++] = p[j];
    }
    if (k != nValues) { logf3(c, fmi3Error, "nValues = %zu, the references hold %zu values", nValues, k); return fmi3Error; }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                          size_t nValueReferences, const fmi3Float64 values[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    size_t i, j, k = 0;
    if (!c) return fmi3Error;
    if (c->phase == ST_TERMINATED) { logf3(c, fmi3Error, "fmi3SetFloat64 after fmi3Terminate"); return fmi3Error; }
    for (i = 0; i < nValueReferences; i++) {  /* check every value first: a refused call changes nothing */
        size_t count;
        int w;
        double *p = model_variable(&c->m, valueReferences[i], 0, &count, &w);
        if (!p || !w) { logf3(c, fmi3Error, "value reference %u cannot be set", valueReferences[i]); return fmi3Error; }
        if (w == 2 && c->phase != ST_INSTANTIATED && c->phase != ST_INITIALIZATION) {
            logf3(c, fmi3Error, "parameter %u is fixed after initialisation", valueReferences[i]);
            return fmi3Error;
        }
        if (k + count > nValues) { logf3(c, fmi3Error, "values array too short (%zu)", nValues); return fmi3Error; }
        for (j = 0; j < count; j++, k++) {
            if (!isfinite(values[k])) {
                logf3(c, fmi3Error, "value %g for reference %u (element %zu) is not finite", values[k],
                      valueReferences[i], j);
                return fmi3Error;
            }
        }
    }
    if (k != nValues) { logf3(c, fmi3Error, "nValues = %zu, the references hold %zu values", nValues, k); return fmi3Error; }
    for (i = 0, k = 0; i < nValueReferences; i++) {
        size_t count;
        int w;
        double *p = model_variable(&c->m, valueReferences[i], 0, &count, &w);
        for (j = 0; j < count; j++) p[j] = values[k++];
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int64 values[], size_t nValues)
{
    Instance *c = (Instance *)instance;
    size_t i;
    if (!c || nValues < nValueReferences) return fmi3Error;
    for (i = 0; i < nValueReferences; i++) {
        if (valueReferences[i] != VR_CLAMP_COUNT) { logf3(c, fmi3Error, "unknown Int64 value reference %u", valueReferences[i]); return fmi3Error; }
        values[i] = (fmi3Int64)c->m.clamp_count;
    }
    return fmi3OK;
}

/* ---- FMU state ------------------------------------------------------------------------------------------- */
fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    Instance *c = (Instance *)instance, *copy;
    if (!c || !FMUState) return fmi3Error;
    copy = *FMUState ? (Instance *)*FMUState : (Instance *)malloc(sizeof(Instance));
    if (!copy) return fmi3Error;
    memcpy(copy, c, sizeof(Instance));
    *FMUState = copy;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    Instance *c = (Instance *)instance, *s = (Instance *)FMUState;
    if (!c || !s) return fmi3Error;
    c->m = s->m;  /* the model and the clock; the instance keeps its own name and callbacks */
    c->phase = s->phase; c->t0 = s->t0; c->h = s->h; c->n = s->n;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)instance;
    if (FMUState) { free(*FMUState); *FMUState = NULL; }
    return fmi3OK;
}

#define STATE_TAG_SIZE 64  /* the instantiation token heads every serialized state */
#define STATE_SIZE (STATE_TAG_SIZE + sizeof(ModelData) + 2 * sizeof(double) + sizeof(long long) + sizeof(int))

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)instance; (void)FMUState;
    if (!size) return fmi3Error;
    *size = STATE_SIZE;
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[],
                                 size_t size)
{
    Instance *s = (Instance *)FMUState;
    int phase;
    fmi3Byte *p = serializedState;
    (void)instance;
    if (!s || size < STATE_SIZE) return fmi3Error;
    memset(p, 0, STATE_TAG_SIZE);
    memcpy(p, INSTANTIATION_TOKEN, strlen(INSTANTIATION_TOKEN) < STATE_TAG_SIZE ? strlen(INSTANTIATION_TOKEN) : STATE_TAG_SIZE - 1);
    p += STATE_TAG_SIZE;
    memcpy(p, &s->m, sizeof(ModelData)); p += sizeof(ModelData);
    memcpy(p, &s->t0, sizeof(double)); p += sizeof(double);
    memcpy(p, &s->h, sizeof(double)); p += sizeof(double);
    memcpy(p, &s->n, sizeof(long long)); p += sizeof(long long);
    phase = (int)s->phase;
    memcpy(p, &phase, sizeof(int));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    Instance *c = (Instance *)instance, *s;
    int phase, i;
    char tag[STATE_TAG_SIZE];
    const fmi3Byte *p = serializedState;
    if (!c || !FMUState || !serializedState) return fmi3Error;
    if (size != STATE_SIZE) {
        logf3(c, fmi3Error, "serialized state has %zu bytes, expected %zu", size, (size_t)STATE_SIZE);
        return fmi3Error;
    }
    memset(tag, 0, sizeof(tag));
    memcpy(tag, INSTANTIATION_TOKEN, strlen(INSTANTIATION_TOKEN) < STATE_TAG_SIZE ? strlen(INSTANTIATION_TOKEN) : STATE_TAG_SIZE - 1);
    if (memcmp(p, tag, STATE_TAG_SIZE) != 0) { logf3(c, fmi3Error, "serialized state is from another FMU build"); return fmi3Error; }
    p += STATE_TAG_SIZE;
    s = *FMUState ? (Instance *)*FMUState : (Instance *)malloc(sizeof(Instance));
    if (!s) return fmi3Error;
    memcpy(s, c, sizeof(Instance));  /* identity (name, callbacks) from the receiving instance */
    memcpy(&s->m, p, sizeof(ModelData)); p += sizeof(ModelData);
    memcpy(&s->t0, p, sizeof(double)); p += sizeof(double);
    memcpy(&s->h, p, sizeof(double)); p += sizeof(double);
    memcpy(&s->n, p, sizeof(long long)); p += sizeof(long long);
    memcpy(&phase, p, sizeof(int));
    s->phase = (Phase)phase;
    for (i = 0; i < N_C + N_S; i++) {
        if (!isfinite(s->m.nh[i])) { if (!*FMUState) free(s); logf3(c, fmi3Error, "serialized state is not finite"); return fmi3Error; }
    }
    if (phase < ST_INSTANTIATED || phase > ST_TERMINATED || !isfinite(s->m.lambda_m) || !isfinite(s->m.lambda_prev)
        || model_check_inputs(&s->m, tag, sizeof(tag))) {
        if (!*FMUState) free(s);
        logf3(c, fmi3Error, "serialized state is invalid");
        return fmi3Error;
    }
    *FMUState = s;
    return fmi3OK;
}
