#include <math.h>
#include <string.h>
#define N_X ${n}
#define N_U ${n_u}
${drift}
/* Dormand-Prince 5(4) (the system is autonomous: no nodes c_i): advance x over the times
   t[0] < t[1] < ... < t[n_t - 1], writing x at each into out (n_t x N_X). h: the step to try
   first, updated. Returns 0, or 1 when max_steps steps did not reach a time, 2 when the state
   is not finite. */
int plant_advance(double *x, const double *u, int n_t, const double *t, double *out, double rtol, double atol,
                  double *h, long max_steps) {
    static const double a21 = 1.0 / 5, a31 = 3.0 / 40, a32 = 9.0 / 40, a41 = 44.0 / 45, a42 = -56.0 / 15,
        a43 = 32.0 / 9, a51 = 19372.0 / 6561, a52 = -25360.0 / 2187, a53 = 64448.0 / 6561, a54 = -212.0 / 729,
        a61 = 9017.0 / 3168, a62 = -355.0 / 33, a63 = 46732.0 / 5247, a64 = 49.0 / 176, a65 = -5103.0 / 18656,
        b1 = 35.0 / 384, b3 = 500.0 / 1113, b4 = 125.0 / 192, b5 = -2187.0 / 6784, b6 = 11.0 / 84,
        e1 = 71.0 / 57600, e3 = -71.0 / 16695, e4 = 71.0 / 1920, e5 = -17253.0 / 339200, e6 = 22.0 / 525,
        e7 = -1.0 / 40;
    double k1[N_X], k2[N_X], k3[N_X], k4[N_X], k5[N_X], k6[N_X], k7[N_X], y[N_X], z[N_X];
    double now = t[0];
    memcpy(out, x, sizeof(double) * N_X);
    if (*h <= 0.0) *h = t[n_t - 1] - t[0];
    plant_f(x, u, k1);
    for (int i_t = 1; i_t < n_t; ++i_t) {
        long steps = 0;
        while (now < t[i_t]) {
            if (++steps > max_steps) return 1;
            double remaining = t[i_t] - now, step = *h < remaining ? *h : remaining;
            int last = step >= remaining;
            if (!last && remaining - step < 1e-12 * remaining) { step = remaining; last = 1; }
            for (int i = 0; i < N_X; ++i) y[i] = x[i] + step * a21 * k1[i];
            plant_f(y, u, k2);
            for (int i = 0; i < N_X; ++i) y[i] = x[i] + step * (a31 * k1[i] + a32 * k2[i]);
            plant_f(y, u, k3);
            for (int i = 0; i < N_X; ++i) y[i] = x[i] + step * (a41 * k1[i] + a42 * k2[i] + a43 * k3[i]);
            plant_f(y, u, k4);
            for (int i = 0; i < N_X; ++i)
                y[i] = x[i] + step * (a51 * k1[i] + a52 * k2[i] + a53 * k3[i] + a54 * k4[i]);
            plant_f(y, u, k5);
            for (int i = 0; i < N_X; ++i)
                y[i] = x[i] + step * (a61 * k1[i] + a62 * k2[i] + a63 * k3[i] + a64 * k4[i] + a65 * k5[i]);
            plant_f(y, u, k6);
            for (int i = 0; i < N_X; ++i)
                z[i] = x[i] + step * (b1 * k1[i] + b3 * k3[i] + b4 * k4[i] + b5 * k5[i] + b6 * k6[i]);
            plant_f(z, u, k7);
            double error = 0.0;
            for (int i = 0; i < N_X; ++i) {
                double e = step * (e1 * k1[i] + e3 * k3[i] + e4 * k4[i] + e5 * k5[i] + e6 * k6[i] + e7 * k7[i]);
                double scale = atol + rtol * fmax(fabs(x[i]), fabs(z[i]));
                error += (e / scale) * (e / scale);
            }
            error = sqrt(error / N_X);
            if (!isfinite(error)) return 2;
            double factor = error > 0.0 ? 0.9 * pow(error, -0.2) : 5.0;
            factor = factor > 5.0 ? 5.0 : (factor < 0.2 ? 0.2 : factor);
            if (error <= 1.0) {
                memcpy(x, z, sizeof(double) * N_X);
                memcpy(k1, k7, sizeof(double) * N_X);
                now = last ? t[i_t] : now + step;
                if (!last || factor < 1.0) *h = step * factor;
            } else {
                *h = step * (factor < 1.0 ? factor : 0.2);
            }
        }
        memcpy(out + i_t * N_X, x, sizeof(double) * N_X);
    }
    return 0;
}
