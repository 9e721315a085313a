/* FMI 3.0 co-simulation interface of ${p}, written by fotsm (fotsm export-fmu --fmi 3): the
 * FMI 3.0 functions over the FMU's state and sampling (${p}_fmu_instance.h, which says how it
 * samples). A refused sample makes doStep return fmi3Warning. Every fmi3 function of the
 * standard is defined (importers resolve them all at load); those of model exchange, scheduled
 * execution, clocks and event mode return fmi3Error.
 *
 * Memory: FMI 3.0 gives an FMU no allocation callbacks, so fmi3InstantiateCoSimulation and
 * fmi3GetFMUState/fmi3DeserializeFMUState allocate with calloc, and fmi3FreeInstance and
 * fmi3FreeFMUState free it; nothing else is allocated: the controller's state lives in the
 * instance. */
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"
#include "${p}_fmu_instance.h"

#define INSTANTIATION_TOKEN "$guid"
/* The Int32 variable, the status of the last sample, then the independent variable time (value
 * references are unique across types). */
enum { VR_STATUS = ${P}_N_REALS, VR_TIME = ${P}_N_REALS + 1 };

typedef ${p}_fmu Snapshot;

typedef struct {
    char *name;
    fmi3InstanceEnvironment environment;
    fmi3LogMessageCallback log;
    fmi3Boolean logging;
    Snapshot now;
} Instance;

static void say(const Instance *instance, fmi3Status status, const char *category, const char *message)
{
    if (instance->logging && instance->log != NULL) {
        instance->log(instance->environment, status, category, message);
    }
}

static fmi3Status unsupported(fmi3Instance instance, const char *what)
{
    if (instance != NULL) {
        say((const Instance *)instance, fmi3Error, "logStatusError", what);
    }
    return fmi3Error;
}

/* A get or set of a type the FMU has no variable of: fine for no value reference. */
static fmi3Status none_of(fmi3Instance instance, size_t nValueReferences, const char *what)
{
    return nValueReferences == 0 ? fmi3OK : unsupported(instance, what);
}

/* ---- common functions ---- */

const char *fmi3GetVersion(void)
{
    return fmi3Version;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[])
{
    (void)nCategories;
    (void)categories;
    ((Instance *)instance)->logging = loggingOn;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    if (logMessage != NULL) {
        logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU is for co-simulation only");
    }
    return NULL;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate)
{
    Instance *instance;
    size_t length;
    (void)resourcePath;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)requiredIntermediateVariables;
    (void)nRequiredIntermediateVariables;
    (void)intermediateUpdate;
    if (instantiationToken == NULL || strcmp(instantiationToken, INSTANTIATION_TOKEN) != 0 || instanceName == NULL ||
        eventModeUsed) {
        if (logMessage != NULL) {
            logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                       "this FMU has no event mode, and its instantiation token is " INSTANTIATION_TOKEN);
        }
        return NULL;
    }
    instance = (Instance *)calloc(1, sizeof(Instance));
    if (instance == NULL) {
        return NULL;
    }
    length = strlen(instanceName) + 1;
    instance->name = (char *)calloc(length, 1);
    if (instance->name == NULL) {
        free(instance);
        return NULL;
    }
    memcpy(instance->name, instanceName, length);
    instance->environment = instanceEnvironment;
    instance->log = logMessage;
    instance->logging = loggingOn;
    ${p}_fmu_start(&instance->now);
    return instance;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    return fmi3InstantiateModelExchange(instanceName, instantiationToken, resourcePath, visible, loggingOn, instanceEnvironment,
                                        logMessage);
}

void fmi3FreeInstance(fmi3Instance instance)
{
    Instance *self = (Instance *)instance;
    if (self != NULL) {
        free(self->name);
        free(self);
    }
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    ${p}_fmu_begin(&((Instance *)instance)->now, startTime);
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    (void)instance;
    return fmi3OK;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterEventMode: the FMU has no event mode");
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    (void)instance;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    ${p}_fmu_start(&((Instance *)instance)->now);
    return fmi3OK;
}

/* ---- getting and setting variable values ---- */

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          fmi3Float64 values[], size_t nValues)
{
    size_t i;
    if (nValues < nValueReferences) {
        return unsupported(instance, "fmi3GetFloat64: fewer values than value references");
    }
    for (i = 0; i < nValueReferences; ++i) {
        if (valueReferences[i] == VR_TIME) {
            values[i] = ((const Instance *)instance)->now.time;
        } else if (${p}_fmu_get_real(&((const Instance *)instance)->now, valueReferences[i], &values[i]) != ${P}_FMU_OK) {
            return unsupported(instance, "fmi3GetFloat64: no Float64 variable has this value reference");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                          const fmi3Float64 values[], size_t nValues)
{
    size_t i;
    if (nValues < nValueReferences) {
        return unsupported(instance, "fmi3SetFloat64: fewer values than value references");
    }
    for (i = 0; i < nValueReferences; ++i) {
        int result = ${p}_fmu_set_real(&((Instance *)instance)->now, valueReferences[i], values[i]);
        if (result == ${P}_FMU_NAN) {
            return unsupported(instance, "fmi3SetFloat64: a parameter must not be NaN");
        }
        if (result != ${P}_FMU_OK) {
            return unsupported(instance, "fmi3SetFloat64: only the inputs x and the tunable parameters can be set");
        }
    }
    return fmi3OK;
}

fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Int32 values[], size_t nValues)
{
    size_t i;
    if (nValues < nValueReferences) {
        return unsupported(instance, "fmi3GetInt32: fewer values than value references");
    }
    for (i = 0; i < nValueReferences; ++i) {
        if (valueReferences[i] != VR_STATUS) {
            return unsupported(instance, "fmi3GetInt32: the only Int32 variable is the status");
        }
        values[i] = (fmi3Int32)((const Instance *)instance)->now.status;
    }
    return fmi3OK;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Int32 values[], size_t nValues)
{
    (void)valueReferences;
    (void)values;
    (void)nValues;
    return none_of(instance, nValueReferences, "fmi3SetInt32: the status is an output");
}

/* The types the FMU has no variable of. */
#define NO_VARIABLES_OF(Type, CType)                                                                                      \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,  \
                             CType values[], size_t nValues)                                                             \
    {                                                                                                                     \
        (void)valueReferences;                                                                                            \
        (void)values;                                                                                                     \
        (void)nValues;                                                                                                    \
        return none_of(instance, nValueReferences, "fmi3Get" #Type ": the FMU has no variable of this type");             \
    }                                                                                                                     \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,  \
                             const CType values[], size_t nValues)                                                       \
    {                                                                                                                     \
        (void)valueReferences;                                                                                            \
        (void)values;                                                                                                     \
        (void)nValues;                                                                                                    \
        return none_of(instance, nValueReferences, "fmi3Set" #Type ": the FMU has no variable of this type");             \
    }

NO_VARIABLES_OF(Float32, fmi3Float32)
NO_VARIABLES_OF(Int8, fmi3Int8)
NO_VARIABLES_OF(UInt8, fmi3UInt8)
NO_VARIABLES_OF(Int16, fmi3Int16)
NO_VARIABLES_OF(UInt16, fmi3UInt16)
NO_VARIABLES_OF(UInt32, fmi3UInt32)
NO_VARIABLES_OF(Int64, fmi3Int64)
NO_VARIABLES_OF(UInt64, fmi3UInt64)
NO_VARIABLES_OF(Boolean, fmi3Boolean)
NO_VARIABLES_OF(String, fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return none_of(instance, nValueReferences, "fmi3GetBinary: the FMU has no Binary variable");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    (void)valueReferences;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return none_of(instance, nValueReferences, "fmi3SetBinary: the FMU has no Binary variable");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[])
{
    (void)valueReferences;
    (void)values;
    return none_of(instance, nValueReferences, "fmi3GetClock: the FMU has no clock");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[])
{
    (void)valueReferences;
    (void)values;
    return none_of(instance, nValueReferences, "fmi3SetClock: the FMU has no clock");
}

/* ---- variable dependencies, FMU states, derivatives ---- */

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference, size_t *nDependencies)
{
    (void)valueReference;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies: the dependencies are in modelDescription.xml");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
                                       fmi3ValueReference independents[], size_t elementIndicesOfIndependents[],
                                       fmi3DependencyKind dependencyKinds[], size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies: the dependencies are in modelDescription.xml");
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    const Instance *self = (const Instance *)instance;
    if (${p}_fmu_save(&self->now, sizeof self->now, FMUState, calloc) != ${P}_FMU_OK) {
        return unsupported(instance, "fmi3GetFMUState: out of memory");
    }
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    if (FMUState == NULL) {
        return unsupported(instance, "fmi3SetFMUState: no state given");
    }
    ((Instance *)instance)->now = *(const Snapshot *)FMUState;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    (void)instance;
    free(*FMUState);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    (void)instance;
    (void)FMUState;
    *size = sizeof(Snapshot);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{
    if (${p}_fmu_serialize(FMUState, serializedState, size) != ${P}_FMU_OK) {
        return unsupported(instance, "fmi3SerializeFMUState: no state, or the buffer is smaller than fmi3SerializedFMUStateSize");
    }
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size, fmi3FMUState *FMUState)
{
    int result = ${p}_fmu_save(serializedState, size, FMUState, calloc);
    if (result == ${P}_FMU_NOT_A_STATE) {
        return unsupported(instance, "fmi3DeserializeFMUState: the serialized state is not of this FMU");
    }
    return result == ${P}_FMU_OK ? fmi3OK : unsupported(instance, "fmi3DeserializeFMUState: out of memory");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                        fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetDirectionalDerivative: the FMU provides no directional derivatives");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[], size_t nSeed,
                                    fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative: the FMU provides no adjoint derivatives");
}

/* ---- configuration mode, clocks, discrete states: not provided ---- */

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterConfigurationMode: the FMU has no structural parameters");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3ExitConfigurationMode: the FMU has no structural parameters");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                  fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences;
    (void)intervals;
    (void)qualifiers;
    return none_of(instance, nValueReferences, "fmi3GetIntervalDecimal: the FMU has no clock");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                   fmi3UInt64 counters[], fmi3UInt64 resolutions[], fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences;
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return none_of(instance, nValueReferences, "fmi3GetIntervalFraction: the FMU has no clock");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                               fmi3Float64 shifts[])
{
    (void)valueReferences;
    (void)shifts;
    return none_of(instance, nValueReferences, "fmi3GetShiftDecimal: the FMU has no clock");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)counters;
    (void)resolutions;
    return none_of(instance, nValueReferences, "fmi3GetShiftFraction: the FMU has no clock");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                  const fmi3Float64 intervals[])
{
    (void)valueReferences;
    (void)intervals;
    return none_of(instance, nValueReferences, "fmi3SetIntervalDecimal: the FMU has no clock");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                   const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)counters;
    (void)resolutions;
    return none_of(instance, nValueReferences, "fmi3SetIntervalFraction: the FMU has no clock");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                               const fmi3Float64 shifts[])
{
    (void)valueReferences;
    (void)shifts;
    return none_of(instance, nValueReferences, "fmi3SetShiftDecimal: the FMU has no clock");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)counters;
    (void)resolutions;
    return none_of(instance, nValueReferences, "fmi3SetShiftFraction: the FMU has no clock");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EvaluateDiscreteStates: the FMU has no event mode");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate;
    (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined;
    (void)nextEventTime;
    return unsupported(instance, "fmi3UpdateDiscreteStates: the FMU has no event mode");
}

/* ---- model exchange: not provided ---- */

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterContinuousTimeMode: co-simulation only");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep: co-simulation only");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return unsupported(instance, "fmi3SetTime: co-simulation only");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3SetContinuousStates: co-simulation only");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates)
{
    (void)derivatives;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStateDerivatives: co-simulation only");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    (void)eventIndicators;
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetEventIndicators: co-simulation only");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStates: co-simulation only");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    (void)nominals;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates: co-simulation only");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)instance;
    *nEventIndicators = 0;
    return fmi3OK;
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)instance;
    *nContinuousStates = 0;
    return fmi3OK;
}

/* ---- co-simulation ---- */

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterStepMode: the FMU has no event mode (it is in step mode after initialization)");
}

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)orders;
    (void)values;
    (void)nValues;
    return unsupported(instance, "fmi3GetOutputDerivatives: the outputs are held between samples");
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    Instance *self = (Instance *)instance;
    int result = ${p}_fmu_do_step(&self->now, currentCommunicationPoint, communicationStepSize);
    (void)noSetFMUStatePriorToCurrentPoint;
    *eventHandlingNeeded = fmi3False;
    *terminateSimulation = fmi3False;
    *earlyReturn = fmi3False;
    *lastSuccessfulTime = self->now.time;
    if (result == ${P}_FMU_NEGATIVE_STEP) {
        return unsupported(instance, "fmi3DoStep: the communication step size must not be negative");
    }
    if (result == ${P}_FMU_REFUSED) {
        say(self, fmi3Warning, "logStatusWarning", "a sample was refused (see the status output): u is held");
        return fmi3Warning;
    }
    return fmi3OK;
}

/* ---- scheduled execution: not provided ---- */

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference, fmi3Float64 activationTime)
{
    (void)clockReference;
    (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition: co-simulation only");
}
