/* The state and the sampling of ${p}'s FMU (see ${p}_fmu_instance.h). */
#include <math.h>
#include <stddef.h>
#include <string.h>

#include "${p}_fmu_instance.h"

/* Which entries of the parameters a master may set (1), and which are fixed (0). */
static const unsigned char tunable[${P}_N_PARAMS > 0 ? ${P}_N_PARAMS : 1] = {$tunable};

void ${p}_fmu_start(${p}_fmu *fmu)
{
    memset(fmu, 0, sizeof *fmu);
    ${p}_init(&fmu->state);
    memcpy(fmu->params, ${p}_default_params, sizeof ${p}_default_params);
}

void ${p}_fmu_begin(${p}_fmu *fmu, double start_time)
{
    fmu->start_time = start_time;
    fmu->time = start_time;
    fmu->next_sample = 0;
}

int ${p}_fmu_get_real(const ${p}_fmu *fmu, unsigned int reference, double *value)
{
    if (reference < ${P}_VR_U) {
        *value = fmu->inputs[reference];
    } else if (reference < ${P}_VR_PARAMS) {
        *value = fmu->outputs[reference - ${P}_VR_U];
    } else if (reference < ${P}_N_REALS) {
        *value = (double)fmu->params[reference - ${P}_VR_PARAMS];
    } else {
        return ${P}_FMU_UNKNOWN;
    }
    return ${P}_FMU_OK;
}

int ${p}_fmu_set_real(${p}_fmu *fmu, unsigned int reference, double value)
{
    if (reference < ${P}_VR_U) {
        fmu->inputs[reference] = value;
        return ${P}_FMU_OK;
    }
    if (reference >= ${P}_N_REALS) {
        return ${P}_FMU_UNKNOWN;
    }
    if (reference < ${P}_VR_PARAMS || !tunable[reference - ${P}_VR_PARAMS]) {
        return ${P}_FMU_NOT_SETTABLE;
    }
    if (isnan(value)) {
        return ${P}_FMU_NAN;
    }
    fmu->params[reference - ${P}_VR_PARAMS] = (${p}_real)value;
    return ${P}_FMU_OK;
}

/* One sample at time t from the inputs: u and the log on a good sample, the status always. */
static int sample(${p}_fmu *fmu, double t)
{
    ${p}_real x[${P}_N_STATES > 0 ? ${P}_N_STATES : 1];
    ${p}_real u[${P}_N_INPUTS];
    size_t i;
    for (i = 0; i < ${P}_N_STATES; ++i) {
        x[i] = (${p}_real)fmu->inputs[i];
    }
    for (i = 0; i < ${P}_N_INPUTS; ++i) {
        u[i] = (${p}_real)fmu->outputs[i];
    }
    fmu->status = ${p}_step_with(fmu->params, &fmu->state, (${p}_real)t, x, u);
    if (fmu->status != ${P}_OK) {
        return ${P}_FMU_REFUSED;
    }
    for (i = 0; i < ${P}_N_INPUTS; ++i) {
        fmu->outputs[i] = (double)u[i];
    }
    for (i = 0; i < ${P}_N_LOGS; ++i) {
        fmu->outputs[${P}_N_INPUTS + i] = (double)fmu->state.log[i];
    }
    return ${P}_FMU_OK;
}

int ${p}_fmu_do_step(${p}_fmu *fmu, double t, double h)
{
    double end = t + h;
    double first = ceil((t - fmu->start_time) / ${P}_FMU_SAMPLE_PERIOD - 1e-6);
    int result = ${P}_FMU_OK;
    if (!(h >= 0.0)) {
        return ${P}_FMU_NEGATIVE_STEP;
    }
    if (first > (double)fmu->next_sample) {
        fmu->next_sample = (unsigned long)first;
    }
    /* The samples at t_k < end, less a millionth of a period against the rounding of the
     * master's time. */
    for (;;) {
        double t_k = fmu->start_time + (double)fmu->next_sample * ${P}_FMU_SAMPLE_PERIOD;
        if (!(t_k < end - 1e-6 * ${P}_FMU_SAMPLE_PERIOD)) {
            break;
        }
        if (sample(fmu, t_k) != ${P}_FMU_OK) {
            result = ${P}_FMU_REFUSED;
        }
        fmu->next_sample += 1;
    }
    fmu->time = end;
    return result;
}

int ${p}_fmu_save(const void *from, size_t size, void **saved, ${p}_fmu_allocate allocate)
{
    if (from == NULL || size != sizeof(${p}_fmu)) {
        return ${P}_FMU_NOT_A_STATE;
    }
    if (*saved == NULL) {
        *saved = allocate(1, sizeof(${p}_fmu));
        if (*saved == NULL) {
            return ${P}_FMU_NO_MEMORY;
        }
    }
    memcpy(*saved, from, sizeof(${p}_fmu));
    return ${P}_FMU_OK;
}

int ${p}_fmu_serialize(const void *saved, unsigned char *bytes, size_t size)
{
    if (saved == NULL || size < sizeof(${p}_fmu)) {
        return ${P}_FMU_NOT_A_STATE;
    }
    memcpy(bytes, saved, sizeof(${p}_fmu));
    return ${P}_FMU_OK;
}
