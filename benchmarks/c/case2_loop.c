/* The closed loop of the paper's Case 2, written as plain C: the reference for
 * benchmarks/engine.py. The same computation as fotsm's compiled engine, step for step:
 * the model-free law (Eqs. 23, 28, 29) with a backward-difference estimate of x2', the
 * default RBF layout (5 nodes on the diagonal of [-1, 1]^3, shared width), W and the
 * filter stepped as in fotsm, and the plant x1' = x2, x2' = x2^3 + 0.1 sin(20 t) + u
 * integrated by RK4 over each sample with u held. It stores t, x, u and s at every sample.
 *
 * Usage: case2_loop N_SAMPLES TS REPEATS  -> prints the best wall time (s), the final state,
 * the last input and the best CPU time of the process (s; on a shared machine, the time it ran).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define L 5
#define DIM 3

static double sig_power(double v, double a) {
    if (a == 1.0) return v;
    double sign = (v > 0) - (v < 0);
    return sign * pow(fabs(v), a);
}

static void plant(double t, const double *x, double u, double *dx) {
    dx[0] = x[1];
    dx[1] = x[1] * x[1] * x[1] + 0.1 * sin(20.0 * t) + u;
}

static void rk4(double t, double *x, double u, double h) {
    double k1[2], k2[2], k3[2], k4[2], trial[2];
    plant(t, x, u, k1);
    for (int i = 0; i < 2; i++) trial[i] = x[i] + 0.5 * h * k1[i];
    plant(t + 0.5 * h, trial, u, k2);
    for (int i = 0; i < 2; i++) trial[i] = x[i] + 0.5 * h * k2[i];
    plant(t + 0.5 * h, trial, u, k3);
    for (int i = 0; i < 2; i++) trial[i] = x[i] + h * k3[i];
    plant(t + h, trial, u, k4);
    for (int i = 0; i < 2; i++) x[i] = x[i] + h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
}

static double run(long n_samples, double Ts, double *t_out, double *x_out, double *u_out, double *s_out) {
    const double beta[2] = {10.0, 7.0}, alphas[2] = {9.0 / 23.0, 9.0 / 16.0};
    const double gain = 40.0, chi = 5.0, rate = Ts / 50.0, a = exp(-chi * Ts);
    double centres[L * DIM], inv_two_width_sq[L], weights[L] = {0}, phi[L], y[DIM];
    const double spacing = 2.0 / (L - 1), width = sqrt(DIM) * spacing;
    for (int i = 0; i < L; i++) {
        for (int j = 0; j < DIM; j++) centres[i * DIM + j] = -1.0 + i * spacing;
        inv_two_width_sq[i] = 1.0 / (2.0 * width * width);
    }
    double x[2] = {1.0, 0.0}, u = 0.0, filtered = 0.0, xn_prev = 0.0;
    for (long k = 0; k < n_samples; k++) {
        double t = k * Ts;
        t_out[k] = t;
        x_out[2 * k] = x[0];
        x_out[2 * k + 1] = x[1];
        double xn_dot = k == 0 ? 0.0 : (x[1] - xn_prev) / Ts;
        xn_prev = x[1];
        double terms = beta[0] * sig_power(x[0], alphas[0]) + beta[1] * sig_power(x[1], alphas[1]);
        double s = xn_dot + terms;
        y[0] = x[0]; y[1] = x[1]; y[2] = xn_dot;
        double output = 0.0;
        for (int i = 0; i < L; i++) {
            double d2 = 0.0;
            for (int j = 0; j < DIM; j++) { double e = y[j] - centres[i * DIM + j]; d2 += e * e; }
            phi[i] = exp(-d2 * inv_two_width_sq[i]);
            weights[i] += rate * s * phi[i];
            output += weights[i] * phi[i];
        }
        double sign_s = (s > 0) - (s < 0);
        double tau = -gain * sign_s - output / chi;
        filtered = a * filtered + (1.0 - a) * tau;
        u = filtered;
        u_out[k] = u;
        s_out[k] = s;
        if (k + 1 < n_samples) rk4(t, x, u, Ts);
    }
    return x[0];
}

int main(int argc, char **argv) {
    long n = argc > 1 ? atol(argv[1]) : 100001;
    double Ts = argc > 2 ? atof(argv[2]) : 1e-4;
    int repeats = argc > 3 ? atoi(argv[3]) : 20;
    double *t = malloc(n * sizeof(double)), *x = malloc(2 * n * sizeof(double));
    double *u = malloc(n * sizeof(double)), *s = malloc(n * sizeof(double));
    double best = 1e300, best_cpu = 1e300;
    for (int r = 0; r < repeats; r++) {
        struct timespec a, b, ca, cb;
        clock_gettime(CLOCK_MONOTONIC, &a);
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ca);
        run(n, Ts, t, x, u, s);
        clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &cb);
        clock_gettime(CLOCK_MONOTONIC, &b);
        double elapsed = (b.tv_sec - a.tv_sec) + 1e-9 * (b.tv_nsec - a.tv_nsec);
        double cpu = (cb.tv_sec - ca.tv_sec) + 1e-9 * (cb.tv_nsec - ca.tv_nsec);
        if (elapsed < best) best = elapsed;
        if (cpu < best_cpu) best_cpu = cpu;
    }
    printf("%.9f %.17g %.17g %.17g %.9f\n", best, x[2 * (n - 1)], x[2 * (n - 1) + 1], u[n - 1], best_cpu);
    free(t); free(x); free(u); free(s);
    return 0;
}
