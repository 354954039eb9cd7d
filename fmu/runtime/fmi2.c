/* rotor-inflow FMU: FMI 2.0 co-simulation glue (the model is in model.c, shared with the FMI 3 glue). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"
#include "model.h"

typedef enum { ST_INSTANTIATED, ST_INITIALIZATION, ST_STEP, ST_TERMINATED } Phase;

typedef struct {
    ModelData m;
    ModelData scratch;   /* doStep's backup and the initialisation preview: off the stack (the wake history) */
    Phase phase;
    double t0, h;
    long long n;  /* time = t0 + n h */
    char name[128];
    fmi2CallbackFunctions cb;
    int logging;
} Instance;

static void log_fmi2(Instance *c, fmi2Status status, const char *fmt, ...)
{
    char buf[512];
    va_list ap;
    if (!c || !c->cb.logger) return;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof(buf), fmt, ap);
    va_end(ap);
    c->cb.logger(c->cb.componentEnvironment, c->name, status, status == fmi2OK ? "logAll" : "logStatusError", "%s",
                 buf);
}

static double now2(const Instance *c) { return c->t0 + (double)c->n * c->h; }

static void defaults(Instance *c)
{
    c->h = FIXED_STEP;
    c->m.radius = BUILD_RADIUS;
    c->m.rotation_sense = 1.0;
    c->m.rotor_speed = DEFAULT_ROTOR_SPEED;
    c->m.air_density = 1.225;
    model_reset(&c->m);
    c->phase = ST_INSTANTIATED;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    Instance *c = (Instance *)comp;
    (void)nCategories; (void)categories;
    if (!c) return fmi2Error;
    c->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance *c;
    (void)fmuResourceLocation; (void)visible;
    if (!functions) return NULL;
    if (fmuType != fmi2CoSimulation) {
        if (functions->logger) functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                                                 "logStatusError", "only co-simulation is supported");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, INSTANTIATION_TOKEN) != 0) {
        if (functions->logger) functions->logger(functions->componentEnvironment, instanceName, fmi2Error,
                                                 "logStatusError", "wrong GUID: this binary was built for %s",
                                                 INSTANTIATION_TOKEN);
        return NULL;
    }
    c = (Instance *)calloc(1, sizeof(Instance));
    if (!c) return NULL;
    snprintf(c->name, sizeof(c->name), "%s", instanceName ? instanceName : "rotor_inflow");
    c->cb = *functions;
    c->logging = loggingOn;
    defaults(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) { free(comp); }

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *c = (Instance *)comp;
    (void)toleranceDefined; (void)tolerance; (void)stopTimeDefined; (void)stopTime;
    if (!c || c->phase != ST_INSTANTIATED) return fmi2Error;
    if (!isfinite(startTime)) { log_fmi2(c, fmi2Error, "startTime = %g is not finite", startTime); return fmi2Error; }
    c->t0 = startTime;
    c->n = 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!c || c->phase != ST_INSTANTIATED) { log_fmi2(c, fmi2Error, "fmi2EnterInitializationMode in the wrong state"); return fmi2Error; }
    c->phase = ST_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    char msg[256];
    if (!c || c->phase != ST_INITIALIZATION) { log_fmi2(c, fmi2Error, "fmi2ExitInitializationMode in the wrong state"); return fmi2Error; }
    if (model_initialize(&c->m, msg, sizeof(msg))) { log_fmi2(c, fmi2Error, "initialisation failed: %s", msg); return fmi2Error; }
    c->phase = ST_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    if (!c) return fmi2Error;
    if (c->phase != ST_STEP && c->phase != ST_INITIALIZATION) { log_fmi2(c, fmi2Error, "fmi2Terminate in the wrong state"); return fmi2Error; }
    c->phase = ST_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    Instance *c = (Instance *)comp;
    fmi2CallbackFunctions cb;
    char name[128];
    int logging;
    if (!c) return fmi2Error;
    cb = c->cb; logging = c->logging;
    memcpy(name, c->name, sizeof(name));
    memset(c, 0, sizeof(Instance));
    c->cb = cb; c->logging = logging;
    memcpy(c->name, name, sizeof(name));
    defaults(c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    ModelData *src;
    size_t i;
    char msg[256];
    if (!c) return fmi2Error;
    src = &c->m;
    if (c->phase == ST_INITIALIZATION) {  /* the initial unknowns: the steady state of the inputs set so far */
        c->scratch = c->m;
        if (model_initialize(&c->scratch, msg, sizeof(msg)) == 0) src = &c->scratch;
    }
    for (i = 0; i < nvr; i++) {
        size_t count;
        int w;
        double *p;
        if (vr[i] == VR_TIME) { value[i] = now2(c); continue; }
        p = model_variable(src, vr[i], 1, &count, &w);
        if (!p) { log_fmi2(c, fmi2Error, "unknown Real value reference %u", vr[i]); return fmi2Error; }
        value[i] = *p;
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *c = (Instance *)comp;
    size_t i, count;
    int w;
    if (!c) return fmi2Error;
    if (c->phase == ST_TERMINATED) { log_fmi2(c, fmi2Error, "fmi2SetReal after fmi2Terminate"); return fmi2Error; }
    for (i = 0; i < nvr; i++) {  /* check every value first: a refused call changes nothing */
        double *p = model_variable(&c->m, vr[i], 1, &count, &w);
        if (!p || !w) { log_fmi2(c, fmi2Error, "value reference %u cannot be set", vr[i]); return fmi2Error; }
        if (w == 2 && c->phase != ST_INSTANTIATED && c->phase != ST_INITIALIZATION) {
            log_fmi2(c, fmi2Error, "parameter %u is fixed after initialisation", vr[i]);
            return fmi2Error;
        }
        if (!isfinite(value[i])) { log_fmi2(c, fmi2Error, "value %g for reference %u is not finite", value[i], vr[i]); return fmi2Error; }
    }
    for (i = 0; i < nvr; i++) *model_variable(&c->m, vr[i], 1, &count, &w) = value[i];
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    Instance *c = (Instance *)comp;
    size_t i;
    if (!c) return fmi2Error;
    for (i = 0; i < nvr; i++) {
        if (vr[i] != VR_CLAMP_COUNT) { log_fmi2(c, fmi2Error, "unknown Integer value reference %u", vr[i]); return fmi2Error; }
        value[i] = (fmi2Integer)(c->m.clamp_count > 2147483647L ? 2147483647L : c->m.clamp_count);
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)vr; (void)nvr; (void)value;
    log_fmi2((Instance *)comp, fmi2Error, "this FMU has no Integer inputs");
    return fmi2Error;
}

fmi2Status fmi2GetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    (void)comp; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetBoolean(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    (void)comp; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)comp; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)comp; (void)vr; (void)value;
    return nvr == 0 ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    Instance *c = (Instance *)comp, *copy;
    if (!c || !state) return fmi2Error;
    copy = *state ? (Instance *)*state : (Instance *)malloc(sizeof(Instance));
    if (!copy) return fmi2Error;
    memcpy(copy, c, sizeof(Instance));
    *state = copy;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate state)
{
    Instance *c = (Instance *)comp, *s = (Instance *)state;
    if (!c || !s) return fmi2Error;
    c->m = s->m;  /* the model and the clock; the instance keeps its own name and callbacks */
    c->phase = s->phase; c->t0 = s->t0; c->h = s->h; c->n = s->n;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *state)
{
    (void)comp;
    if (state) { free(*state); *state = NULL; }
    return fmi2OK;
}

#define STATE_TAG_SIZE 64  /* the GUID heads every serialized state */
#define STATE_SIZE (STATE_TAG_SIZE + sizeof(ModelData) + 2 * sizeof(double) + sizeof(long long) + sizeof(int))

static void state_tag(char *tag)
{
    size_t n = strlen(INSTANTIATION_TOKEN);
    memset(tag, 0, STATE_TAG_SIZE);
    memcpy(tag, INSTANTIATION_TOKEN, n < STATE_TAG_SIZE ? n : STATE_TAG_SIZE - 1);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate state, size_t *size)
{
    (void)comp; (void)state;
    if (!size) return fmi2Error;
    *size = STATE_SIZE;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate state, fmi2Byte serialized[], size_t size)
{
    Instance *s = (Instance *)state;
    fmi2Byte *p = serialized;
    int phase;
    (void)comp;
    if (!s || size < STATE_SIZE) return fmi2Error;
    state_tag((char *)p); p += STATE_TAG_SIZE;
    memcpy(p, &s->m, sizeof(ModelData)); p += sizeof(ModelData);
    memcpy(p, &s->t0, sizeof(double)); p += sizeof(double);
    memcpy(p, &s->h, sizeof(double)); p += sizeof(double);
    memcpy(p, &s->n, sizeof(long long)); p += sizeof(long long);
    phase = (int)s->phase;
    memcpy(p, &phase, sizeof(int));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serialized[], size_t size, fmi2FMUstate *state)
{
    Instance *c = (Instance *)comp, *s;
    const fmi2Byte *p = serialized;
    char tag[STATE_TAG_SIZE];
    int phase, i;
    if (!c || !state || !serialized) return fmi2Error;
    if (size != STATE_SIZE) { log_fmi2(c, fmi2Error, "serialized state has %zu bytes, expected %zu", size, (size_t)STATE_SIZE); return fmi2Error; }
    state_tag(tag);
    if (memcmp(p, tag, STATE_TAG_SIZE) != 0) { log_fmi2(c, fmi2Error, "serialized state is from another FMU build"); return fmi2Error; }
    p += STATE_TAG_SIZE;
    s = *state ? (Instance *)*state : (Instance *)malloc(sizeof(Instance));
    if (!s) return fmi2Error;
    memcpy(s, c, sizeof(Instance));
    memcpy(&s->m, p, sizeof(ModelData)); p += sizeof(ModelData);
    memcpy(&s->t0, p, sizeof(double)); p += sizeof(double);
    memcpy(&s->h, p, sizeof(double)); p += sizeof(double);
    memcpy(&s->n, p, sizeof(long long)); p += sizeof(long long);
    memcpy(&phase, p, sizeof(int));
    s->phase = (Phase)phase;
    for (i = 0; i < N_C + N_S; i++) {
        if (!isfinite(s->m.nh[i])) { if (!*state) free(s); log_fmi2(c, fmi2Error, "serialized state is not finite"); return fmi2Error; }
    }
    if (phase < ST_INSTANTIATED || phase > ST_TERMINATED || !isfinite(s->m.lambda_m) || !isfinite(s->m.lambda_prev)
        || model_check_inputs(&s->m, tag, sizeof(tag))) {
        if (!*state) free(s);
        log_fmi2(c, fmi2Error, "serialized state is invalid");
        return fmi2Error;
    }
    *state = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component comp, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    log_fmi2((Instance *)comp, fmi2Error, "directional derivatives are not provided (see inflow_core.linearize)");
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)comp; (void)vr; (void)nvr; (void)order; (void)value;
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)comp; (void)vr; (void)nvr; (void)order; (void)value;
    return fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    Instance *c = (Instance *)comp;
    double now, steps_f;
    long long k, steps;
    char msg[256];
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!c) return fmi2Error;
    if (c->phase != ST_STEP) { log_fmi2(c, fmi2Error, "fmi2DoStep called in the wrong state"); return fmi2Error; }
    now = now2(c);
    if (!(communicationStepSize > 0.0) || !isfinite(communicationStepSize)) {
        log_fmi2(c, fmi2Error, "communicationStepSize = %g must be finite and > 0", communicationStepSize);
        return fmi2Error;
    }
    if (fabs(currentCommunicationPoint - now) > 1e-12 * fmax(1.0, fabs(now))) {
        log_fmi2(c, fmi2Error, "currentCommunicationPoint = %.17g, expected %.17g", currentCommunicationPoint, now);
        return fmi2Error;
    }
    steps_f = communicationStepSize / c->h;
    if (steps_f > MAX_STEPS_PER_CALL) {
        log_fmi2(c, fmi2Error, "communicationStepSize = %g s is %g internal steps; at most %g per call",
                 communicationStepSize, steps_f, (double)MAX_STEPS_PER_CALL);
        return fmi2Error;
    }
    steps = llround(steps_f);
    if (steps < 1 || fabs(steps_f - (double)steps) > 1e-9 * fmax(1.0, steps_f)) {
        log_fmi2(c, fmi2Error, "communicationStepSize = %.17g is not a multiple of the fixed internal step %.17g",
             communicationStepSize, c->h);
        return fmi2Error;
    }
    {
        /* a failed doStep leaves the instance as it was at the communication point (model.h: MODEL_PREFIX) */
        memcpy(&c->scratch, &c->m, MODEL_PREFIX);
        for (k = 0; k < steps; k++) {
            if (model_step(&c->m, c->h, msg, sizeof(msg))) {
                log_fmi2(c, fmi2Error, "doStep at t = %.17g: %s", now2(c) + (double)k * c->h, msg);
                memcpy(&c->m, &c->scratch, MODEL_PREFIX);
                return fmi2Error;
            }
        }
        c->n += steps;
    }
    model_outputs(&c->m);
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component comp) { (void)comp; return fmi2Error; }

fmi2Status fmi2GetStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Status *value)
{
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value)
{
    Instance *c = (Instance *)comp;
    if (!c || s != fmi2LastSuccessfulTime) return fmi2Discard;
    *value = now2(c);
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetStringStatus(fmi2Component comp, const fmi2StatusKind s, fmi2String *value)
{
    (void)comp; (void)s; (void)value;
    return fmi2Discard;
}
