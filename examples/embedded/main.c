/* A 1 kHz control loop, bare-metal style: a timer interrupt reads the sensors, runs one sample
 * of the exported controller, saturates u and writes it to the actuator.
 *
 * controller.h and controller.c come from fotsm (see README.md):
 *     fotsm export-c case2_1khz.toml --name controller --precision single --out generated
 * The controller's Ts must be the timer's period: export a design made with Ts = 1e-3. */
#include "controller.h"
#include "hal.h"

#define SAMPLE_HZ 1000u
#define U_MAX 20.0f /* the actuator's limit */

static controller_state state;          /* the controller's state: yours, here static */
static controller_real u_held = 0.0f;   /* the last good command, held on a refused sample */
static unsigned long sample_count = 0u;

static controller_real saturate(controller_real u)
{
    if (u > U_MAX) {
        return U_MAX;
    }
    if (u < -U_MAX) {
        return -U_MAX;
    }
    return u;
}

/* The timer's interrupt handler (name it as your vector table does, e.g. TIM2_IRQHandler). */
void control_interrupt(void)
{
    controller_real x[CONTROLLER_N_STATES];
    controller_real u = u_held;
    int status;
    hal_clear_timer();
    x[0] = hal_read_position();
    x[1] = hal_read_velocity();
    status = controller_step(&state, (controller_real)sample_count / (controller_real)SAMPLE_HZ, x, &u);
    if (status != CONTROLLER_OK) {
        hal_report_fault(status); /* u and the state are unchanged: hold the last command */
    }
    u_held = saturate(u);
    hal_write_actuator(u_held);
    ++sample_count;
}

int main(void)
{
    hal_init();
    controller_init(&state); /* the state at export: learned weights included */
    hal_start_timer(SAMPLE_HZ);
    for (;;) {
        hal_wait_for_interrupt();
    }
}
