#ifdef INCLPV_SIGNALS
static double sig_p[N_P + 1], sig_rho[N_P + 1], sig_x_star[N_X], sig_y_star[N_Y], sig_d_hat[N_U];
#define LOG(to, from, size) memcpy(to, from, sizeof(double) * (size))
#else
#define LOG(to, from, size)
#endif
