#ifdef INCLPV_SIGNALS
/* the step, then its signals into one array: p, rho (N_P each), x* (N_X), y* (N_Y), d_hat (N_U) */
void NAME_step_logged(NAME_state *state, const double *x, const double *r, const double *d, double *u, double *out);
void NAME_step_logged(NAME_state *state, const double *x, const double *r, const double *d, double *u, double *out) {
    NAME_step(state, x, r, d, u);
    memcpy(out, sig_p, sizeof(double) * N_P); out += N_P;
    memcpy(out, sig_rho, sizeof(double) * N_P); out += N_P;
    memcpy(out, sig_x_star, sizeof(double) * N_X); out += N_X;
    memcpy(out, sig_y_star, sizeof(double) * N_Y); out += N_Y;
    memcpy(out, sig_d_hat, sizeof(double) * N_U);
}
#endif
