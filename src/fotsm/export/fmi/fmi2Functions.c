/* FMI 2.0 co-simulation interface of ${p}, written by fotsm (fotsm export-fmu): the FMI 2.0
 * functions over the FMU's state and sampling (${p}_fmu_instance.h, which says how it samples).
 * A refused sample makes doStep return fmi2Warning.
 *
 * Memory: the instance and the FMU states are allocated through the callbacks given to
 * fmi2Instantiate, and nothing else is: the controller's state lives in the instance. */
#include <stddef.h>
#include <string.h>

#include "fmi2Functions.h"
#include "${p}_fmu_instance.h"

#define GUID "$guid"
/* The Integer variable: the status of the last sample. */
enum { VR_STATUS = 0 };

typedef ${p}_fmu Snapshot;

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
    ${p}_fmu_start(&instance->now);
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
    ${p}_fmu_begin(&instance->now, startTime);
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
    ${p}_fmu_start(&((Instance *)c)->now);
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    size_t i;
    for (i = 0; i < nvr; ++i) {
        if (${p}_fmu_get_real(&((const Instance *)c)->now, vr[i], &value[i]) != ${P}_FMU_OK) {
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
    size_t i;
    for (i = 0; i < nvr; ++i) {
        int result = ${p}_fmu_set_real(&((Instance *)c)->now, vr[i], value[i]);
        if (result == ${P}_FMU_NAN) {
            return unsupported(c, "fmi2SetReal: a parameter must not be NaN");
        }
        if (result != ${P}_FMU_OK) {
            return unsupported(c, "fmi2SetReal: only the inputs x and the tunable parameters can be set");
        }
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
    if (${p}_fmu_save(&instance->now, sizeof instance->now, FMUstate, instance->callbacks.allocateMemory) != ${P}_FMU_OK) {
        return unsupported(c, "fmi2GetFMUstate: out of memory");
    }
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
    if (${p}_fmu_serialize(FMUstate, (unsigned char *)serializedState, size) != ${P}_FMU_OK) {
        return unsupported(c, "fmi2SerializeFMUstate: no state, or the buffer is smaller than fmi2SerializedFMUstateSize");
    }
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate)
{
    int result = ${p}_fmu_save(serializedState, size, FMUstate, ((Instance *)c)->callbacks.allocateMemory);
    if (result == ${P}_FMU_NOT_A_STATE) {
        return unsupported(c, "fmi2DeSerializeFMUstate: the serialized state is not of this FMU");
    }
    return result == ${P}_FMU_OK ? fmi2OK : unsupported(c, "fmi2DeSerializeFMUstate: out of memory");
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

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentCommunicationPoint)
{
    Instance *instance = (Instance *)c;
    int result = ${p}_fmu_do_step(&instance->now, currentCommunicationPoint, communicationStepSize);
    (void)noSetFMUStatePriorToCurrentCommunicationPoint;
    if (result == ${P}_FMU_NEGATIVE_STEP) {
        return unsupported(c, "fmi2DoStep: the communication step size must not be negative");
    }
    if (result == ${P}_FMU_REFUSED) {
        say(instance, fmi2Warning, "logStatusWarning", "a sample was refused (see the status output): u is held");
        return fmi2Warning;
    }
    return fmi2OK;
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
