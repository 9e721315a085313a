/* Stubs of hal.h so that the example compiles and links: a board support package replaces them. */
#include "hal.h"

static volatile float position_register = 1.0f;
static volatile float velocity_register = 0.0f;
static volatile float actuator_register = 0.0f;
static volatile int fault_register = 0;

void hal_init(void) {}
void hal_start_timer(unsigned int hz) { (void)hz; }
void hal_clear_timer(void) {}
float hal_read_position(void) { return position_register; }
float hal_read_velocity(void) { return velocity_register; }
void hal_write_actuator(float u) { actuator_register = u; }
void hal_report_fault(int status) { fault_register = status; }
void hal_wait_for_interrupt(void) {}
