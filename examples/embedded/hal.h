/* A stubbed hardware abstraction layer for the example: replace each function by your board's
 * (CMSIS, a vendor HAL, or registers). Angles in rad, velocities in rad/s, u in the actuator's
 * unit. */
#ifndef HAL_H
#define HAL_H

void hal_init(void);
/* Start a periodic timer interrupt at `hz` that calls control_interrupt(). */
void hal_start_timer(unsigned int hz);
/* Acknowledge the timer interrupt. */
void hal_clear_timer(void);
/* The measured state: position and velocity of the plant (encoder, tachometer, observer). */
float hal_read_position(void);
float hal_read_velocity(void);
/* Write the command to the actuator (a PWM duty, a DAC, a current reference). */
void hal_write_actuator(float u);
/* Report a refused sample (a sensor fault): count it, raise an alarm. */
void hal_report_fault(int status);
/* Sleep until the next interrupt. */
void hal_wait_for_interrupt(void);

#endif
