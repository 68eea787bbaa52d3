/* du = CM m + DM e: the filter M's output */
static void filter_output(const double *m, const double *e, double *du) {
    for (int i = 0; i < N_Y; ++i) {
        double v = 0.0;
        for (int j = 0; j < N_M; ++j) v += CM[i * N_M + j] * m[j];
        for (int j = 0; j < N_Y; ++j) v += DM_[i * N_Y + j] * e[j];
        du[i] = v;
    }
}

/* u += Cd k + Dd du: the discrete LPV controller's output */
static void lpv_output(const double *Cd, const double *Dd, const double *k, const double *du, double *u) {
    for (int i = 0; i < N_U; ++i) {
        double v = u[i];
        for (int j = 0; j < N_K; ++j) v += Cd[i * N_K + j] * k[j];
        for (int j = 0; j < N_Y; ++j) v += Dd[i * N_Y + j] * du[j];
        u[i] = v;
    }
}

/* m <- AM m + BM e, k <- Ad k + Bd du */
static void filter_and_lpv_update(double *m, double *k, const double *e, const double *du, const double *Ad,
                                  const double *Bd) {
    double t[N_M + N_K + 1];
    for (int i = 0; i < N_M; ++i) {
        double v = 0.0;
        for (int j = 0; j < N_M; ++j) v += AM[i * N_M + j] * m[j];
        for (int j = 0; j < N_Y; ++j) v += BM[i * N_Y + j] * e[j];
        t[i] = v;
    }
    for (int i = 0; i < N_K; ++i) {
        double v = 0.0;
        for (int j = 0; j < N_K; ++j) v += Ad[i * N_K + j] * k[j];
        for (int j = 0; j < N_Y; ++j) v += Bd[i * N_Y + j] * du[j];
        t[N_M + i] = v;
    }
    memcpy(m, t, sizeof(double) * N_M);
    memcpy(k, t + N_M, sizeof(double) * N_K);
}
