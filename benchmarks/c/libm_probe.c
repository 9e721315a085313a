/* The newlib side of benchmarks/libm.py: on the emulated Cortex-M4F (fotsm's PIL start-up and
 * memory map), read (function, a, b) triples of doubles from the host file args.bin and write,
 * for each, the double and the float result (as doubles) to results.bin. Functions: 0 exp,
 * 1 pow, 2 sin, 3 cos, 4 tanh, 5 log. */
#include <math.h>
#include <stdio.h>

int main(void)
{
    FILE *in = fopen("args.bin", "rb");
    FILE *out = fopen("results.bin", "wb");
    double triple[3];
    if (in == NULL || out == NULL) {
        return 3;
    }
    while (fread(triple, sizeof triple[0], 3, in) == 3) {
        double a = triple[1], b = triple[2], r[2];
        float af = (float)a, bf = (float)b;
        switch ((int)triple[0]) {
        case 0: r[0] = exp(a); r[1] = (double)expf(af); break;
        case 1: r[0] = pow(a, b); r[1] = (double)powf(af, bf); break;
        case 2: r[0] = sin(a); r[1] = (double)sinf(af); break;
        case 3: r[0] = cos(a); r[1] = (double)cosf(af); break;
        case 4: r[0] = tanh(a); r[1] = (double)tanhf(af); break;
        default: r[0] = log(a); r[1] = (double)logf(af); break;
        }
        fwrite(r, sizeof r[0], 2, out);
    }
    fclose(out);
    return 0;
}
