/* The state and the sampling of ${p}'s FMU, written by fotsm (fotsm export-fmu), shared by its
 * FMI 2.0 and FMI 3.0 interfaces (fmi2Functions.c, fmi3Functions.c).
 *
 * The controller samples at Ts = $Ts s from the experiment's start time: ${p}_fmu_do_step(t, h)
 * runs ${p}_step_with at every sample time t_k = t_start + k Ts in [t, t + h) with the inputs
 * (the measured state) and the law's parameters as set (sample times before t that no step
 * covered are skipped), and the outputs (u, the logged signals and the step's status) hold the
 * last sample's values. A refused sample (a non-finite measurement, b = 0, a non-finite control)
 * holds u and sets the status. The parameters start as ${p}_default_params; the tunable ones
 * (those ${p}_step_with reads, less the sample period) can be set, and apply from the next sample. */
#ifndef ${P}_FMU_INSTANCE_H
#define ${P}_FMU_INSTANCE_H

#include <stddef.h>

#include "${p}.h"

#define ${P}_FMU_SAMPLE_PERIOD $Ts_literal

/* Value references of the real variables: the inputs, then u, then the logged signals, then
 * entry i of the law's parameters at VR_PARAMS + i. */
enum {
    ${P}_VR_X = 0,
    ${P}_VR_U = ${P}_N_STATES,
    ${P}_VR_LOG = ${P}_N_STATES + ${P}_N_INPUTS,
    ${P}_VR_PARAMS = ${P}_VR_LOG + ${P}_N_LOGS,
    ${P}_N_REALS = ${P}_VR_PARAMS + ${P}_N_PARAMS
};

/* What an FMU state saves: everything that changes while the FMU runs. */
typedef struct {
    ${p}_state state;
    double inputs[${P}_N_STATES > 0 ? ${P}_N_STATES : 1];
    double outputs[${P}_N_INPUTS + ${P}_N_LOGS];
    ${p}_real params[${P}_N_PARAMS > 0 ? ${P}_N_PARAMS : 1];
    int status;
    double start_time;
    double time;
    unsigned long next_sample;
} ${p}_fmu;

/* What the functions below return. */
enum {
    ${P}_FMU_OK = 0,
    ${P}_FMU_UNKNOWN = 1, /* no real variable has this value reference */
    ${P}_FMU_NOT_SETTABLE = 2, /* an output, or a parameter fixed at export */
    ${P}_FMU_NAN = 3, /* a parameter set to NaN */
    ${P}_FMU_REFUSED = 4, /* a sample was refused: u is held, the status says why */
    ${P}_FMU_NEGATIVE_STEP = 5, /* a negative communication step */
    ${P}_FMU_NO_MEMORY = 6, /* the allocation of an FMU state failed */
    ${P}_FMU_NOT_A_STATE = 7 /* no FMU state, or bytes that are not one of this FMU */
};

/* How an FMU state is allocated: (count, size), as calloc and FMI 2.0's allocateMemory. */
typedef void *(*${p}_fmu_allocate)(size_t count, size_t size);

/* The state at export, the parameters at export, no input, time 0. */
void ${p}_fmu_start(${p}_fmu *fmu);
/* A new experiment from start_time (sample k at start_time + k Ts). */
void ${p}_fmu_begin(${p}_fmu *fmu, double start_time);
int ${p}_fmu_get_real(const ${p}_fmu *fmu, unsigned int reference, double *value);
int ${p}_fmu_set_real(${p}_fmu *fmu, unsigned int reference, double value);
/* The samples in [t, t + h); the time becomes t + h. */
int ${p}_fmu_do_step(${p}_fmu *fmu, double t, double h);
/* An FMU state: `size` bytes from `from` (a ${p}_fmu, or its serialized bytes) copied to *saved,
 * allocated with `allocate` when *saved is NULL. */
int ${p}_fmu_save(const void *from, size_t size, void **saved, ${p}_fmu_allocate allocate);
/* The FMU state `saved` as bytes, in a buffer of `size` bytes. */
int ${p}_fmu_serialize(const void *saved, unsigned char *bytes, size_t size);

#endif
