/* FMI 2.0 co-simulation interface of ${p}, written by fotsm (fotsm export-fmu).
 *
 * The controller samples at Ts = $Ts s from the experiment's start time: doStep(t, h) runs
 * NAME_step at every sample time t_k = t_start + k Ts in [t, t + h) with the inputs (the measured
 * state) as set (sample times before t that no doStep covered are skipped), and the outputs (u, the logged signals and the step's status) hold the last
 * sample's values. A refused sample (a non-finite measurement, b = 0, a non-finite control)
 * holds u, sets the status output and makes doStep return fmi2Warning.
 *
 * Memory: the instance and the FMU states are allocated through the callbacks given to
 * fmi2Instantiate, and nothing else is: the controller's state lives in the instance. */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "fmi2Functions.h"
#include "${p}.h"

#define GUID "$guid"
#define SAMPLE_PERIOD $Ts_literal
/* Value references of the Real variables: the inputs, then u, then the logged signals. */
enum { VR_X = 0, VR_U = ${P}_N_STATES, VR_LOG = ${P}_N_STATES + ${P}_N_INPUTS, N_REALS = VR_LOG + ${P}_N_LOGS };
/* The Integer variable: the status of the last sample. */
enum { VR_STATUS = 0 };

/* What an FMU state saves: everything that changes while the FMU runs. */
typedef struct {
    ${p}_state state;
    fmi2Real inputs[${P}_N_STATES > 0 ? ${P}_N_STATES : 1];
    fmi2Real outputs[${P}_N_INPUTS + ${P}_N_LOGS];
    fmi2Integer status;
    fmi2Real start_time;
    fmi2Real time;
    unsigned long next_sample;
} Snapshot;

typedef struct {
    fmi2CallbackFunctions callbacks;
    char *name;
    fmi2Boolean logging;
    Snapshot now;
} Instance;

static void say(const Instance *instance, fmi2Status status, const char *category, const char *message)
{
    if (instance->logging && instance->callbacks.logger != NULL) {
        instance->callbacks.logger(instance->callbacks.componentEnvironment, instance->name, status, category, "%s", message);
    }
}

static void start(Instance *instance)
{
    memset(&instance->now, 0, sizeof instance->now);
    ${p}_init(&instance->now.state);
}

static fmi2Status unsupported(fmi2Component c, const char *what)
{
    if (c != NULL) {
        say((const Instance *)c, fmi2Error, "logStatusError", what);
    }
    return fmi2Error;
}

/* ---- common functions ---- */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[])
{
    (void)nCategories;
    (void)categories;
    ((Instance *)c)->logging = loggingOn;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID, fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn)
{
    Instance *instance;
    size_t length;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions == NULL || functions->allocateMemory == NULL || functions->freeMemory == NULL) {
        return NULL;
    }
    if (fmuType != fmi2CoSimulation || fmuGUID == NULL || strcmp(fmuGUID, GUID) != 0 || instanceName == NULL) {
        if (functions->logger != NULL) {
            functions->logger(functions->componentEnvironment, instanceName, fmi2Error, "logStatusError",
                              "this FMU is for co-simulation only, with the GUID " GUID);
        }
        return NULL;
    }
    instance = (Instance *)functions->allocateMemory(1, sizeof(Instance));
    if (instance == NULL) {
        return NULL;
    }
    length = strlen(instanceName) + 1;
    instance->name = (char *)functions->allocateMemory(length, 1);
    if (instance->name == NULL) {
        functions->freeMemory(instance);
        return NULL;
    }
    memcpy(instance->name, instanceName, length);
    instance->callbacks = *functions;
    instance->logging = loggingOn;
    start(instance);
    return instance;
}

void fmi2FreeInstance(fmi2Component c)
{
    Instance *instance = (Instance *)c;
    if (instance != NULL) {
        fmi2CallbackFreeMemory release = instance->callbacks.freeMemory;
        release(instance->name);
        release(instance);
    }
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    Instance *instance = (Instance *)c;
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    instance->now.start_time = startTime;
    instance->now.time = startTime;
    instance->now.next_sample = 0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    (void)c;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    start((Instance *)c);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    const Instance *instance = (const Instance *)c;
    size_t i;
    for (i = 0; i < nvr; ++i) {
        if (vr[i] < VR_U) {
            value[i] = instance->now.inputs[vr[i]];
        } else if (vr[i] < N_REALS) {
            value[i] = instance->now.outputs[vr[i] - VR_U];
        } else {
            return unsupported(c, "fmi2GetReal: no Real variable has this value reference");
        }
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    size_t i;
    for (i = 0; i < nvr; ++i) {
        if (vr[i] != VR_STATUS) {
            return unsupported(c, "fmi2GetInteger: the only Integer variable is the status (value reference 0)");
        }
        value[i] = ((const Instance *)c)->now.status;
    }
    return fmi2OK;
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetBoolean: the FMU has no Boolean variable");
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2GetString: the FMU has no String variable");
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    Instance *instance = (Instance *)c;
    size_t i;
    for (i = 0; i < nvr; ++i) {
        if (vr[i] >= VR_U) {
            return unsupported(c, "fmi2SetReal: only the inputs x (value references 0 to N_STATES - 1) can be set");
        }
        instance->now.inputs[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetInteger: the status is an output");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetBoolean: the FMU has no Boolean variable");
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    (void)vr;
    (void)value;
    return nvr == 0 ? fmi2OK : unsupported(c, "fmi2SetString: the FMU has no String variable");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    Instance *instance = (Instance *)c;
    Snapshot *saved = (Snapshot *)*FMUstate;
    if (saved == NULL) {
        saved = (Snapshot *)instance->callbacks.allocateMemory(1, sizeof(Snapshot));
        if (saved == NULL) {
            return unsupported(c, "fmi2GetFMUstate: out of memory");
        }
    }
    *saved = instance->now;
    *FMUstate = saved;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    if (FMUstate == NULL) {
        return unsupported(c, "fmi2SetFMUstate: no state given");
    }
    ((Instance *)c)->now = *(const Snapshot *)FMUstate;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    if (*FMUstate != NULL) {
        ((Instance *)c)->callbacks.freeMemory(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)c;
    (void)FMUstate;
    *size = sizeof(Snapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    if (FMUstate == NULL || size < sizeof(Snapshot)) {
        return unsupported(c, "fmi2SerializeFMUstate: no state, or the buffer is smaller than fmi2SerializedFMUstateSize");
    }
    memcpy(serializedState, FMUstate, sizeof(Snapshot));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate)
{
    fmi2FMUstate target = *FMUstate;
    if (size != sizeof(Snapshot)) {
        return unsupported(c, "fmi2DeSerializeFMUstate: the serialized state is not of this FMU");
    }
    if (target == NULL) {
        target = ((Instance *)c)->callbacks.allocateMemory(1, sizeof(Snapshot));
        if (target == NULL) {
            return unsupported(c, "fmi2DeSerializeFMUstate: out of memory");
        }
    }
    memcpy(target, serializedState, sizeof(Snapshot));
    *FMUstate = target;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative: the FMU provides no directional derivatives");
}

/* ---- model exchange: not provided (the functions exist because importers resolve them all) ---- */

fmi2Status fmi2EnterEventMode(fmi2Component c)
{
    return unsupported(c, "fmi2EnterEventMode: co-simulation only");
}

fmi2Status fmi2NewDiscreteStates(fmi2Component c, fmi2EventInfo *fmi2eventInfo)
{
    (void)fmi2eventInfo;
    return unsupported(c, "fmi2NewDiscreteStates: co-simulation only");
}

fmi2Status fmi2EnterContinuousTimeMode(fmi2Component c)
{
    return unsupported(c, "fmi2EnterContinuousTimeMode: co-simulation only");
}

fmi2Status fmi2CompletedIntegratorStep(fmi2Component c, fmi2Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi2Boolean *enterEventMode, fmi2Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    return unsupported(c, "fmi2CompletedIntegratorStep: co-simulation only");
}

fmi2Status fmi2SetTime(fmi2Component c, fmi2Real time)
{
    (void)time;
    return unsupported(c, "fmi2SetTime: co-simulation only");
}

fmi2Status fmi2SetContinuousStates(fmi2Component c, const fmi2Real x[], size_t nx)
{
    (void)x;
    (void)nx;
    return unsupported(c, "fmi2SetContinuousStates: co-simulation only");
}

fmi2Status fmi2GetDerivatives(fmi2Component c, fmi2Real derivatives[], size_t nx)
{
    (void)derivatives;
    (void)nx;
    return unsupported(c, "fmi2GetDerivatives: co-simulation only");
}

fmi2Status fmi2GetEventIndicators(fmi2Component c, fmi2Real eventIndicators[], size_t ni)
{
    (void)eventIndicators;
    (void)ni;
    return unsupported(c, "fmi2GetEventIndicators: co-simulation only");
}

fmi2Status fmi2GetContinuousStates(fmi2Component c, fmi2Real x[], size_t nx)
{
    (void)x;
    (void)nx;
    return unsupported(c, "fmi2GetContinuousStates: co-simulation only");
}

fmi2Status fmi2GetNominalsOfContinuousStates(fmi2Component c, fmi2Real x_nominal[], size_t nx)
{
    (void)x_nominal;
    (void)nx;
    return unsupported(c, "fmi2GetNominalsOfContinuousStates: co-simulation only");
}

/* ---- co-simulation ---- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
                                       const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives: the inputs are sampled, not interpolated");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[],
                                        fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives: the outputs are held between samples");
}

/* One sample at time t from the inputs: u and the log on a good sample, the status always. */
static fmi2Status sample(Instance *instance, fmi2Real t)
{
    ${p}_real x[${P}_N_STATES > 0 ? ${P}_N_STATES : 1];
    ${p}_real u[${P}_N_INPUTS];
    size_t i;
    int status;
    for (i = 0; i < ${P}_N_STATES; ++i) {
        x[i] = (${p}_real)instance->now.inputs[i];
    }
    for (i = 0; i < ${P}_N_INPUTS; ++i) {
        u[i] = (${p}_real)instance->now.outputs[i];
    }
    status = ${p}_step(&instance->now.state, (${p}_real)t, x, u);
    instance->now.status = status;
    if (status != ${P}_OK) {
        say(instance, fmi2Warning, "logStatusWarning", "a sample was refused (see the status output): u is held");
        return fmi2Warning;
    }
    for (i = 0; i < ${P}_N_INPUTS; ++i) {
        instance->now.outputs[i] = (fmi2Real)u[i];
    }
    for (i = 0; i < ${P}_N_LOGS; ++i) {
        instance->now.outputs[${P}_N_INPUTS + i] = (fmi2Real)instance->now.state.log[i];
    }
    return fmi2OK;
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint)
{
    Instance *instance = (Instance *)c;
    fmi2Real end = currentCommunicationPoint + communicationStepSize;
    fmi2Status result = fmi2OK;
    fmi2Real first = ceil((currentCommunicationPoint - instance->now.start_time) / SAMPLE_PERIOD - 1e-6);
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    if (!(communicationStepSize >= 0.0)) {
        return unsupported(c, "fmi2DoStep: the communication step size must not be negative");
    }
    if (first > (fmi2Real)instance->now.next_sample) {
        instance->now.next_sample = (unsigned long)first;
    }
    /* The samples at t_k < end, less a millionth of a period against the rounding of the
     * master's time. */
    for (;;) {
        fmi2Real t = instance->now.start_time + (fmi2Real)instance->now.next_sample * SAMPLE_PERIOD;
        if (!(t < end - 1e-6 * SAMPLE_PERIOD)) {
            break;
        }
        if (sample(instance, t) != fmi2OK) {
            result = fmi2Warning;
        }
        instance->now.next_sample += 1;
    }
    instance->now.time = end;
    return result;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep: doStep never runs asynchronously");
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    if (s != fmi2DoStepStatus) {
        return unsupported(c, "fmi2GetStatus: only fmi2DoStepStatus");
    }
    *value = fmi2OK;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    if (s != fmi2LastSuccessfulTime) {
        return unsupported(c, "fmi2GetRealStatus: only fmi2LastSuccessfulTime");
    }
    *value = ((const Instance *)c)->now.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetIntegerStatus: no integer status");
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    if (s != fmi2Terminated) {
        return unsupported(c, "fmi2GetBooleanStatus: only fmi2Terminated");
    }
    *value = fmi2False;
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    if (s != fmi2PendingStatus) {
        return unsupported(c, "fmi2GetStringStatus: only fmi2PendingStatus");
    }
    *value = "";
    return fmi2OK;
}
