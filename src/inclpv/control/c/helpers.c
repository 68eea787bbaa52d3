/* C = A (r x m) B (m x c), row-major */
static void mat_mul(int r, int m, int c, const double *A, const double *B, double *C) {
    for (int i = 0; i < r; ++i)
        for (int j = 0; j < c; ++j) {
            double sum = 0.0;
            for (int k = 0; k < m; ++k) sum += A[i * m + k] * B[k * c + j];
            C[i * c + j] = sum;
        }
}

#if NEEDS_LU
/* solve A X = B in place (A n x n, B n x c; B becomes X), LU with partial pivoting */
static void lu_solve(int n, int c, double *A, double *B) {
    for (int k = 0; k < n; ++k) {
        int p = k;
        for (int i = k + 1; i < n; ++i) if (fabs(A[i * n + k]) > fabs(A[p * n + k])) p = i;
        if (p != k) {
            for (int j = 0; j < n; ++j) { double t = A[k * n + j]; A[k * n + j] = A[p * n + j]; A[p * n + j] = t; }
            for (int j = 0; j < c; ++j) { double t = B[k * c + j]; B[k * c + j] = B[p * c + j]; B[p * c + j] = t; }
        }
        for (int i = k + 1; i < n; ++i) {
            double f = A[i * n + k] / A[k * n + k];
            A[i * n + k] = f;
            for (int j = k + 1; j < n; ++j) A[i * n + j] -= f * A[k * n + j];
            for (int j = 0; j < c; ++j) B[i * c + j] -= f * B[k * c + j];
        }
    }
    for (int k = n - 1; k >= 0; --k)
        for (int j = 0; j < c; ++j) {
            double sum = B[k * c + j];
            for (int i = k + 1; i < n; ++i) sum -= A[k * n + i] * B[i * c + j];
            B[k * c + j] = sum / A[k * n + k];
        }
}
#endif

#if !DESIGNED && METHOD == METHOD_EXACT
/* E = exp(A), A n x n: the Pade approximant of degree 13 after scaling to 1-norm <= 5.37, then
   squaring (Higham, SIAM J. Matrix Anal. Appl. 26(4), 2005) */
static void expm(int n, const double *A, double *E) {
    static const double b[14] = {64764752532480000.0, 32382376266240000.0, 7771770303897600.0,
        1187353796428800.0, 129060195264000.0, 10559470521600.0, 670442572800.0, 33522128640.0,
        1323241920.0, 40840800.0, 960960.0, 16380.0, 182.0, 1.0};
    double X[DN2 * DN2], X2[DN2 * DN2], X4[DN2 * DN2], X6[DN2 * DN2], U[DN2 * DN2], V[DN2 * DN2], T[DN2 * DN2];
    double norm = 0.0;
    for (int j = 0; j < n; ++j) {
        double col = 0.0;
        for (int i = 0; i < n; ++i) col += fabs(A[i * n + j]);
        if (col > norm) norm = col;
    }
    int s = 0;
    if (norm > 5.371920351148152) s = (int)ceil(log2(norm / 5.371920351148152));
    double scale = ldexp(1.0, -s);
    for (int i = 0; i < n * n; ++i) X[i] = A[i] * scale;
    mat_mul(n, n, n, X, X, X2);
    mat_mul(n, n, n, X2, X2, X4);
    mat_mul(n, n, n, X4, X2, X6);
    for (int i = 0; i < n * n; ++i) T[i] = b[13] * X6[i] + b[11] * X4[i] + b[9] * X2[i];
    mat_mul(n, n, n, X6, T, U);
    for (int i = 0; i < n * n; ++i) U[i] += b[7] * X6[i] + b[5] * X4[i] + b[3] * X2[i] + ((i % (n + 1) == 0) ? b[1] : 0.0);
    mat_mul(n, n, n, X, U, T);
    memcpy(U, T, sizeof(double) * n * n);
    for (int i = 0; i < n * n; ++i) T[i] = b[12] * X6[i] + b[10] * X4[i] + b[8] * X2[i];
    mat_mul(n, n, n, X6, T, V);
    for (int i = 0; i < n * n; ++i) V[i] += b[6] * X6[i] + b[4] * X4[i] + b[2] * X2[i] + ((i % (n + 1) == 0) ? b[0] : 0.0);
    for (int i = 0; i < n * n; ++i) { double u = U[i], v = V[i]; U[i] = v + u; V[i] = v - u; }
    lu_solve(n, n, V, U);
    for (int k = 0; k < s; ++k) { mat_mul(n, n, n, U, U, T); memcpy(U, T, sizeof(double) * n * n); }
    memcpy(E, U, sizeof(double) * n * n);
}
#endif

#if !DESIGNED
/* the discretization of (A, B, C, D) (n states, m inputs, p outputs) at TS by METHOD */
static void discretize(int n, int m, int p, const double *A, const double *B, const double *C, const double *D,
                       double *Ad, double *Bd, double *Cd, double *Dd) {
#if METHOD == METHOD_EXACT
    double M[DN2 * DN2], E[DN2 * DN2];
    int q = n + m;
    memset(M, 0, sizeof(double) * q * q);
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) M[i * q + j] = A[i * n + j] * TS;
        for (int j = 0; j < m; ++j) M[i * q + n + j] = B[i * m + j] * TS;
    }
    expm(q, M, E);
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) Ad[i * n + j] = E[i * q + j];
        for (int j = 0; j < m; ++j) Bd[i * m + j] = E[i * q + n + j];
    }
    memcpy(Cd, C, sizeof(double) * p * n);
    memcpy(Dd, D, sizeof(double) * p * m);
#elif METHOD == METHOD_TUSTIN
    double I_A[DN * DN], R[DN * (DN + DM)], Ct[DN * DP];
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) {
            double a = A[i * n + j] * TS * 0.5, e = (i == j) ? 1.0 : 0.0;
            I_A[i * n + j] = e - a;
            R[i * (n + m) + j] = e + a;
        }
    for (int i = 0; i < n; ++i) for (int j = 0; j < m; ++j) R[i * (n + m) + n + j] = B[i * m + j] * TS;
    double LU[DN * DN];
    memcpy(LU, I_A, sizeof(double) * n * n);
    lu_solve(n, n + m, LU, R);
    for (int i = 0; i < n; ++i) {
        for (int j = 0; j < n; ++j) Ad[i * n + j] = R[i * (n + m) + j];
        for (int j = 0; j < m; ++j) Bd[i * m + j] = R[i * (n + m) + n + j];
    }
    /* Cd = C (I - A TS/2)^-1: solve (I - A TS/2)' Cd' = C' */
    for (int i = 0; i < n; ++i) for (int j = 0; j < n; ++j) LU[i * n + j] = I_A[j * n + i];
    for (int i = 0; i < n; ++i) for (int j = 0; j < p; ++j) Ct[i * p + j] = C[j * n + i];
    lu_solve(n, p, LU, Ct);
    for (int i = 0; i < p; ++i) for (int j = 0; j < n; ++j) Cd[i * n + j] = Ct[j * p + i];
    double CB[DP * DM];
    mat_mul(p, n, m, C, Bd, CB);
    for (int i = 0; i < p * m; ++i) Dd[i] = D[i] + 0.5 * CB[i];
#else
    for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j) Ad[i * n + j] = ((i == j) ? 1.0 : 0.0) + TS * A[i * n + j];
    for (int i = 0; i < n * m; ++i) Bd[i] = TS * B[i];
    memcpy(Cd, C, sizeof(double) * p * n);
    memcpy(Dd, D, sizeof(double) * p * m);
#endif
}

/* the LPV controller's matrices at the scheduling p: base + sum_i p_i slope_i */
static void affine(int size, const double *base, const double *slopes, const double *p, double *out) {
    for (int j = 0; j < size; ++j) {
        double v = base[j];
        for (int i = 0; i < N_P; ++i) v += p[i] * slopes[i * size + j];
        out[j] = v;
    }
}
#endif

#if USES_SATURATE
static double saturate(double v, int channel) {
#if HAS_LIMIT
    double l = LIMIT[channel];
    return v > l ? l : (v < -l ? -l : v);
#else
    (void)channel;
    return v;
#endif
}
#endif
