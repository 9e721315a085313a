/* fotsm's processor-in-the-loop firmware for ${p}: the exported controller on the target, one
 * sample per frame. Over semihosting it reads frames from the host file pil.in (a FIFO the host
 * writes) and answers each on pil.out:
 *
 *   in:  command, t, x[${P}_N_STATES]                     (doubles; command 0 steps, 1 resets,
 *                                                          2 returns to the state at export)
 *   out: status, stack bytes, u[${P}_N_INPUTS], state[${P}_N_STATE], log[${P}_N_LOGS]   (doubles)
 *
 * The step runs between pil_begin() and pil_end(), whose first instructions the instruction
 * counting plugin (insn_count.c) watches; before it, the stack below the caller is painted,
 * and after it the deepest word overwritten gives the step's stack use (libm included). The
 * firmware ends, with exit code 0, when the host closes pil.in. */
#include <stdint.h>
#include <stdio.h>

#include "${p}.h"

enum { IN = 2 + ${P}_N_STATES, OUT = 2 + ${P}_N_INPUTS + ${P}_N_STATE + ${P}_N_LOGS };
enum { PAINTED_WORDS = 4096 }; /* 16 KiB below the caller's frame */
#define PAINT 0xA5A5A5A5u

volatile uint32_t pil_window;

/* The instruction counter's markers: the window opens at the first instruction of
 * pil_begin and closes at the first instruction of pil_end. */
__attribute__((noinline)) void pil_begin(void)
{
    pil_window = 1u;
}

__attribute__((noinline)) void pil_end(void)
{
    pil_window = 2u;
}

static uint32_t *stack_pointer(void)
{
    uint32_t *sp;
    __asm__ volatile("mov %0, sp" : "=r"(sp));
    return sp;
}

int main(void)
{
    static ${p}_state state;
    static double frame[IN];
    static double reply[OUT];
    ${p}_real x[${P}_N_STATES > 0 ? ${P}_N_STATES : 1];
    ${p}_real u[${P}_N_INPUTS] = {0};
    FILE *in = fopen("pil.in", "rb");
    FILE *out = fopen("pil.out", "wb");
    size_t i;
    if (in == NULL || out == NULL) {
        return 3;
    }
    setvbuf(in, NULL, _IONBF, 0);
    setvbuf(out, NULL, _IONBF, 0);
    ${p}_reset(&state);
    pil_begin(); /* an empty window: the markers' own instructions, taken off every step's count */
    pil_end();
    while (fread(frame, sizeof frame[0], IN, in) == IN) {
        int status = ${P}_OK;
        uint32_t *top = stack_pointer();
        uint32_t *deepest = top - PAINTED_WORDS;
        uint32_t *word;
        for (i = 0; i < ${P}_N_STATES; ++i) {
            x[i] = (${p}_real)frame[2 + i];
        }
        for (word = deepest; word < top; ++word) {
            *(volatile uint32_t *)word = PAINT;
        }
        if (frame[0] == 1.0) {
            ${p}_reset(&state);
        } else if (frame[0] == 2.0) {
            ${p}_init(&state);
        } else {
            pil_begin();
            status = ${p}_step(&state, (${p}_real)frame[1], x, u);
            pil_end();
        }
        for (word = deepest; word < top && *(volatile uint32_t *)word == PAINT; ++word) {
        }
        reply[0] = (double)status;
        reply[1] = (double)((uintptr_t)top - (uintptr_t)word);
        for (i = 0; i < ${P}_N_INPUTS; ++i) {
            reply[2 + i] = (double)u[i];
        }
        for (i = 0; i < ${P}_N_STATE; ++i) {
            reply[2 + ${P}_N_INPUTS + i] = (double)state.values[i];
        }
        for (i = 0; i < ${P}_N_LOGS; ++i) {
            reply[2 + ${P}_N_INPUTS + ${P}_N_STATE + i] = (double)state.log[i];
        }
        if (fwrite(reply, sizeof reply[0], OUT, out) != OUT) {
            return 4;
        }
    }
    fclose(out);
    return 0;
}
