/* Start-up of fotsm's processor-in-the-loop firmware on a Cortex-M4F (MPS2 AN386): the vector
 * table, and a reset handler that turns the FPU on, copies .data from its load address,
 * zeroes .bss, opens newlib's semihosting handles and runs main(). Nothing here uses the FPU
 * before it is on: the reset handler moves words only. */
#include <stdint.h>

extern uint32_t __data_load[], __data_start[], __data_end[], __bss_start[], __bss_end[], __stack_top[];
extern int main(void);
extern void exit(int status);
extern void initialise_monitor_handles(void);

void Reset_Handler(void);
void Fault_Handler(void);

/* The first 16 entries of the ARMv7-M vector table: the initial stack pointer, then reset,
 * NMI, hard fault, memory management, bus and usage faults, SVCall, debug monitor, PendSV,
 * SysTick. The firmware enables no interrupt; every fault stops it in Fault_Handler. */
__attribute__((section(".vectors"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(uintptr_t)__stack_top,
    Reset_Handler,
    Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler, Fault_Handler,
    0, 0, 0, 0,
    Fault_Handler, Fault_Handler, 0, Fault_Handler, Fault_Handler,
};

void Fault_Handler(void)
{
    exit(70); /* reported to the host as the firmware's exit code */
}

void Reset_Handler(void)
{
    volatile uint32_t *const cpacr = (volatile uint32_t *)0xE000ED88u;
    uint32_t *source = __data_load;
    uint32_t *target;
    *cpacr |= 0xFu << 20; /* CP10 and CP11 (the FPU): full access */
    __asm__ volatile("dsb\n\tisb" ::: "memory");
    for (target = __data_start; target < __data_end;) {
        *target++ = *source++;
    }
    for (target = __bss_start; target < __bss_end;) {
        *target++ = 0u;
    }
    initialise_monitor_handles();
    exit(main());
}

/* newlib's exit runs the fini hooks that crti.o would provide; this firmware has none. */
void _init(void);
void _fini(void);
void _init(void) {}
void _fini(void) {}
