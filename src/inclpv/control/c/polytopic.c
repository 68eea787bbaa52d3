/* a controller designed in discrete time: its vertex matrices combined with the box's
   multilinear coordinates of p (inclpv.design.discretization.box_coordinates); C and D constant */
static void polytopic(const double *p, double *Ad, double *Bd, double *Cd, double *Dd) {
    memset(Ad, 0, sizeof(double) * N_K * N_K);
    memset(Bd, 0, sizeof(double) * N_K * N_Y);
    for (int v = 0; v < N_V; ++v) {
        double w = 1.0;
        for (int i = 0; i < N_P; ++i) {
            double t = (p[i] - P_LOWER[i]) / P_SPAN[i];
            w *= V_UPPER[v * (N_P > 0 ? N_P : 1) + i] > 0.5 ? t : 1.0 - t;
        }
        for (int i = 0; i < N_K * N_K; ++i) Ad[i] += w * AKV[v * N_K * N_K + i];
        for (int i = 0; i < N_K * N_Y; ++i) Bd[i] += w * BKV[v * N_K * N_Y + i];
    }
    memcpy(Cd, CKD, sizeof(double) * N_U * N_K);
    memcpy(Dd, DKD, sizeof(double) * N_U * N_Y);
}
