"""Polytopic L2-gain LPV output-feedback synthesis (paper Section IV-D, Theorem 3,
Assumption 1; Apkarian & Gahinet 1995, Scherer, Gahinet & Chilali 1997).

Constant Lyapunov matrices X, Y (Assumption 1: the storage function must not depend on
the state for the realization of Section IV-E) and controller variables affine in p:
``Ahat(p) = Ahat_0 + sum_i p_i Ahat_i`` and likewise Bhat, Chat, Dhat. Because only A of
the generalized plant depends on p (affinely) and B_u, C_y, D_zu, D_yw are constant, every
product in the LMI is affine in p; the LMI is therefore affine in p and holding it at the
vertices of the box P is exact. :func:`synthesize` checks that structure before solving.

The solve is made accurate and its result is never trusted (design.md section 6):

1. minimise gamma over the *reduced* LMIs in X and Y alone (the controller variables
   eliminated by the projection lemma, Gahinet & Apkarian 1994; exact vertexwise because
   B_u, C_y, D_zu, D_yw are constant). Clarabel creeps and stalls on the full LMI, whose
   controller variables are unbounded near the optimum; on the reduced one it converges;
2. re-solve after changing the plant's state coordinates so that the last X, Y are
   balanced (equal and diagonal), keeping the best *checked* point, until gamma stops
   improving (``patience`` solves without improvement);
3. check every returned point: the eigenvalues of every LMI block at every vertex;
4. deliver the controller from a second solve of the full LMI (controller variables affine
   in p) at ``gamma = (1 + backoff) * gamma_opt`` that minimises the size of X and Y,
   which keeps I - XY well conditioned and the controller poles moderate;
5. reconstruct the controller at every vertex and check that the closed loop satisfies the
   bounded-real LMI with the reconstructed closed-loop Lyapunov matrix.

With one scheduling variable (a segment P) vertexwise controller variables are affine, so
step 1's optimum is the affine controller's. With more, step 1 is a relaxation and the
back-off solve says so if the affine controller cannot reach ``(1 + backoff) gamma_opt``.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import control as ct
import cvxpy as cp
import numpy as np
from scipy.linalg import block_diag, null_space

from .config import SynthesisSettings
from .plant import GeneralizedPlant

__all__ = ["SynthesisError", "LPVController", "SynthesisResult", "synthesize", "synthesis_lmis", "reduced_lmis",
           "closed_loop_lyapunov", "CONTROLLER_ARRAYS"]

#: Controller arrays in the artifact (design.md section 5), plus the affine coefficients.
CONTROLLER_ARRAYS = ("vertices", "Ak", "Bk", "Ck", "Dk", "Ak0", "Akp", "Bk0", "Bkp", "Ck0", "Ckp", "Dk0", "Dkp")


class SynthesisError(RuntimeError):
    """The synthesis LMIs are infeasible, the solver failed, or its point does not check."""


@dataclass(frozen=True)
class LPVController:
    """Affine LPV controller ``dxk = Ak(p) xk + Bk(p) uk``, ``yk = Ck(p) xk + Dk(p) uk``
    (eq. (incrContr)), input ytilde, output u. ``Ak(p) = Ak0 + sum_i p_i Akp[i]``; ``Ak``
    etc. are the matrices at ``vertices``."""

    vertices: np.ndarray
    Ak0: np.ndarray
    Akp: np.ndarray
    Bk0: np.ndarray
    Bkp: np.ndarray
    Ck0: np.ndarray
    Ckp: np.ndarray
    Dk0: np.ndarray
    Dkp: np.ndarray

    def matrices(self, p):
        """``(Ak, Bk, Ck, Dk)`` at a point p (or a stack of points, shape ``(..., n_p)``)."""
        p = np.asarray(p, dtype=float)
        return tuple(base + np.tensordot(p, slope, axes=([-1], [0]))
                     for base, slope in ((self.Ak0, self.Akp), (self.Bk0, self.Bkp),
                                         (self.Ck0, self.Ckp), (self.Dk0, self.Dkp)))

    @property
    def Ak(self):
        return self.matrices(self.vertices)[0]

    @property
    def Bk(self):
        return self.matrices(self.vertices)[1]

    @property
    def Ck(self):
        return self.matrices(self.vertices)[2]

    @property
    def Dk(self):
        return self.matrices(self.vertices)[3]

    def at(self, p) -> ct.StateSpace:
        """The frozen controller at p as a python-control object (input ytilde, output u)."""
        A, B, C, D = self.matrices(p)
        return ct.ss(A, B, C, D, inputs=["ytilde"], outputs=["u"], name="K")

    def vertex_systems(self) -> list[ct.StateSpace]:
        return [self.at(v) for v in self.vertices]

    def arrays(self) -> dict[str, np.ndarray]:
        return {name: getattr(self, name) for name in CONTROLLER_ARRAYS}

    @classmethod
    def from_arrays(cls, arrays) -> "LPVController":
        names = ("vertices", "Ak0", "Akp", "Bk0", "Bkp", "Ck0", "Ckp", "Dk0", "Dkp")
        return cls(**{n: np.asarray(arrays[n], dtype=float) for n in names})


@dataclass(frozen=True)
class SynthesisResult:
    """A delivered controller, its bound ``gamma``, the optimum ``gamma_opt`` and the
    solver record (``info``: statuses, iterations, checks, conditioning, timings)."""

    controller: LPVController
    gamma: float
    gamma_opt: float
    X: np.ndarray
    Y: np.ndarray
    info: dict = field(default_factory=dict)


# --------------------------------------------------------------------------- the LMIs


@dataclass
class _Variables:
    X: cp.Variable
    Y: cp.Variable
    Ahat: list
    Bhat: list
    Chat: list
    Dhat: list


def _at(coefs, p):
    """Affine expression ``c0 + sum_i p_i c_i`` of cvxpy variables or arrays."""
    expr = coefs[0]
    for value, c in zip(p, coefs[1:]):
        expr = expr + value * c
    return expr


def synthesis_lmis(plant: GeneralizedPlant, X, Y, Ahat, Bhat, Chat, Dhat, gamma, vertex) -> list:
    """The two blocks of the synthesis LMI at one vertex (Scherer, Gahinet, Chilali 1997):
    the bounded-real block (must be negative definite) and ``[[X, I], [I, Y]]`` (positive
    definite). Works on cvxpy expressions and on numpy arrays alike."""
    A = plant.state_matrix(vertex)
    B1, B2, C1, C2 = plant.Bw, plant.Bu, plant.Cz, plant.Cy
    D11, D12, D21 = plant.Dzw, plant.Dzu, plant.Dyw
    Ah, Bh, Ch, Dh = (_at(c, vertex) for c in (Ahat, Bhat, Chat, Dhat))
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    symbolic = any(isinstance(a, cp.Expression) for a in (X, Y, Ahat[0], Bhat[0], Chat[0], Dhat[0]))
    stack = cp.bmat if symbolic else np.block
    t = (lambda e: e.T)
    m11 = A @ Y + Y @ A.T + B2 @ Ch + t(B2 @ Ch)
    m21 = Ah + t(A + B2 @ Dh @ C2)
    m22 = A.T @ X + X @ A + Bh @ C2 + t(Bh @ C2)
    m31 = t(B1 + B2 @ Dh @ D21)
    m32 = t(X @ B1 + Bh @ D21)
    m41 = C1 @ Y + D12 @ Ch
    m42 = C1 + D12 @ Dh @ C2
    m43 = D11 + D12 @ Dh @ D21
    Iw, Iz = np.eye(nw), np.eye(nz)
    bounded_real = stack([
        [m11, t(m21), t(m31), t(m41)],
        [m21, m22, t(m32), t(m42)],
        [m31, m32, -gamma * Iw, t(m43)],
        [m41, m42, m43, -gamma * Iz],
    ])
    coupling = (cp.bmat if isinstance(X, cp.Expression) else np.block)([[X, np.eye(n)], [np.eye(n), Y]])
    return [bounded_real, coupling]


def _new_variables(plant: GeneralizedPlant) -> _Variables:
    n, nu, ny, n_p = plant.n_states, plant.Bu.shape[1], plant.Cy.shape[0], plant.Ap.shape[0]
    return _Variables(
        X=cp.Variable((n, n), symmetric=True),
        Y=cp.Variable((n, n), symmetric=True),
        Ahat=[cp.Variable((n, n)) for _ in range(n_p + 1)],
        Bhat=[cp.Variable((n, ny)) for _ in range(n_p + 1)],
        Chat=[cp.Variable((nu, n)) for _ in range(n_p + 1)],
        Dhat=[cp.Variable((nu, ny)) for _ in range(n_p + 1)],
    )


def _constraints(plant, v: _Variables, gamma, margin: float) -> list:
    constraints = []
    for vertex in plant.vertices:
        bounded_real, coupling = synthesis_lmis(plant, v.X, v.Y, v.Ahat, v.Bhat, v.Chat, v.Dhat, gamma, vertex)
        constraints += [_sym(bounded_real) << -margin * np.eye(bounded_real.shape[0]),
                        _sym(coupling) >> margin * np.eye(coupling.shape[0])]
    return constraints


def _sym(expr):
    return (expr + expr.T) / 2


# --------------------------------------------------------------------------- solving


def _solve(problem: cp.Problem, settings: SynthesisSettings, what: str) -> dict:
    start = time.perf_counter()
    try:
        problem.solve(solver=settings.solver, **settings.solver_options)
    except cp.error.SolverError as err:
        raise SynthesisError(f"{what}: solver {settings.solver} failed: {err}") from None
    seconds = time.perf_counter() - start
    status = problem.status
    if status in (cp.INFEASIBLE, cp.INFEASIBLE_INACCURATE):
        raise SynthesisError(f"{what}: the LMIs are infeasible (solver status {status!r})")
    if status in (cp.UNBOUNDED, cp.UNBOUNDED_INACCURATE) or problem.value is None:
        raise SynthesisError(f"{what}: solver {settings.solver} returned no solution (status {status!r})")
    return {"status": status, "seconds": seconds, "iterations": problem.solver_stats.num_iters}


def _values(v: _Variables) -> dict:
    return {"X": v.X.value, "Y": v.Y.value, "Ahat": [c.value for c in v.Ahat], "Bhat": [c.value for c in v.Bhat],
            "Chat": [c.value for c in v.Chat], "Dhat": [c.value for c in v.Dhat]}


def _check_point(plant, point: dict, gamma: float, tolerance: float, what: str) -> float:
    """Largest eigenvalue violation of the LMIs at the returned point, relative to the
    block's size; raises if any exceeds ``tolerance``."""
    worst = -np.inf
    for k, vertex in enumerate(plant.vertices):
        blocks = synthesis_lmis(plant, point["X"], point["Y"], point["Ahat"], point["Bhat"], point["Chat"],
                                point["Dhat"], gamma, vertex)
        for name, block, sign in (("bounded-real", blocks[0], 1.0), ("[[X, I], [I, Y]]", blocks[1], -1.0)):
            block = (block + block.T) / 2
            violation = sign * np.linalg.eigvalsh(block)[-1 if sign > 0 else 0] / max(1.0, np.abs(block).max())
            worst = max(worst, violation)
            if violation > tolerance:
                raise SynthesisError(
                    f"{what}: the solver's point violates the {name} LMI at vertex p = {vertex.tolist()} "
                    f"(relative eigenvalue {violation:.3g} > tolerance {tolerance:g})"
                )
    return float(worst)


def _balancing(X: np.ndarray, Y: np.ndarray) -> np.ndarray:
    """T with ``T' X T = inv(T) Y inv(T)' = diagonal``: balanced coordinates for X, Y."""
    R = np.linalg.cholesky((Y + Y.T) / 2)
    U, s, _ = np.linalg.svd(R.T @ ((X + X.T) / 2) @ R)
    return R @ U @ np.diag(s**-0.25)


def _transformed(plant: GeneralizedPlant, T: np.ndarray) -> GeneralizedPlant:
    """The plant in coordinates ``x = T x_new``."""
    from dataclasses import replace

    Ti = np.linalg.inv(T)
    return replace(plant, A=Ti @ plant.A @ T, A0=Ti @ plant.A0 @ T, Ap=Ti @ plant.Ap @ T,
                   Bw=Ti @ plant.Bw, Bu=Ti @ plant.Bu, Cz=plant.Cz @ T, Cy=plant.Cy @ T)


def _check_structure(plant: GeneralizedPlant, what: str) -> None:
    """The vertex LMIs are exact only if A(p) is affine and nothing else depends on p."""
    if not np.allclose(plant.A, plant.state_matrix(plant.vertices), rtol=1e-12, atol=1e-12):
        raise SynthesisError(f"{what}: the vertex matrices A are not A0 + sum p_i Ap[i]; vertex LMIs would not be exact")
    if np.any(plant.Dyu != 0):
        raise SynthesisError(f"{what}: D_yu must be 0 (the controller reconstruction assumes it)")


def reduced_lmis(plant: GeneralizedPlant, X, Y, gamma, vertex) -> list:
    """The controller-free LMIs at one vertex (projection lemma): ``N_X' L_X N_X < 0`` with
    ``N_X`` a basis of ker [C_y, D_yw], ``N_Y' L_Y N_Y < 0`` with ``N_Y`` a basis of
    ker [B_u', D_zu'], and ``[[X, I], [I, Y]] > 0``. Works on cvxpy and numpy values."""
    A = plant.state_matrix(vertex)
    B1, C1, D11 = plant.Bw, plant.Cz, plant.Dzw
    n, nw, nz = A.shape[0], B1.shape[1], C1.shape[0]
    stack = cp.bmat if isinstance(X, cp.Expression) else np.block
    NX = null_space(np.hstack([plant.Cy, plant.Dyw]))
    NY = null_space(np.hstack([plant.Bu.T, plant.Dzu.T]))
    TX = block_diag(NX, np.eye(nz))
    TY = block_diag(NY, np.eye(nw))
    LX = stack([[A.T @ X + X @ A, X @ B1, C1.T], [B1.T @ X, -gamma * np.eye(nw), D11.T],
                [C1, D11, -gamma * np.eye(nz)]])
    LY = stack([[A @ Y + Y @ A.T, Y @ C1.T, B1], [C1 @ Y, -gamma * np.eye(nz), D11],
                [B1.T, D11.T, -gamma * np.eye(nw)]])
    coupling = stack([[X, np.eye(n)], [np.eye(n), Y]])
    return [TX.T @ LX @ TX, TY.T @ LY @ TY, coupling]


def _min_gamma(plant: GeneralizedPlant, settings: SynthesisSettings, what: str):
    """Minimise gamma over the reduced LMIs, re-solving in balanced coordinates; returns
    the best checked (gamma, X, Y, T) with X, Y in the coordinates ``x = T x_new``."""
    T = np.eye(plant.n_states)
    best, history, solves, stale = None, [], [], 0
    for _ in range(settings.max_refinements + 1):
        coords = _transformed(plant, T)
        n = coords.n_states
        X, Y = cp.Variable((n, n), symmetric=True), cp.Variable((n, n), symmetric=True)
        gamma = cp.Variable(nonneg=True)
        constraints = []
        for vertex in coords.vertices:
            lx, ly, coupling = reduced_lmis(coords, X, Y, gamma, vertex)
            constraints += [_sym(lx) << -settings.lmi_margin * np.eye(lx.shape[0]),
                            _sym(ly) << -settings.lmi_margin * np.eye(ly.shape[0]),
                            _sym(coupling) >> settings.lmi_margin * np.eye(2 * n)]
        try:
            solves.append(_solve(cp.Problem(cp.Minimize(gamma), constraints), settings, f"{what}: minimising gamma"))
        except SynthesisError:
            if best is None:
                raise
            solves.append({"status": "solver_error", "seconds": 0.0, "iterations": 0})
            break  # a failed refinement: keep the best checked point so far
        value, Xv, Yv = float(gamma.value), _sym(X.value), _sym(Y.value)
        checked = _violation(reduced_lmis, coords, Xv, Yv, value) <= settings.check_tolerance
        solves[-1]["checked"] = bool(checked)
        history.append(value)
        if checked and (best is None or value < best[0] * (1 - settings.improvement_tolerance)):
            best, stale = (value, Xv, Yv, T), 0
        else:
            stale += 1
            if stale >= settings.patience:
                break
        if np.linalg.eigvalsh(Yv)[0] <= 0 or np.linalg.eigvalsh(Xv)[0] <= 0:
            break
        T = T @ _balancing(Xv, Yv)
    if best is None:
        raise SynthesisError(
            f"{what}: minimising gamma: no solver point passed the LMI check (tolerance {settings.check_tolerance:g}); "
            f"gammas returned: {history}"
        )
    return best, history, solves


def _violation(lmis, plant, X, Y, gamma) -> float:
    """Largest relative eigenvalue violation of the LMIs ``lmis(plant, X, Y, gamma, vertex)``
    over all vertices (negative: strictly satisfied). The last block must be positive."""
    worst = -np.inf
    for vertex in plant.vertices:
        blocks = lmis(plant, X, Y, gamma, vertex)
        for k, block in enumerate(blocks):
            block = _sym(block)
            sign = -1.0 if k == len(blocks) - 1 else 1.0
            eig = np.linalg.eigvalsh(block)
            worst = max(worst, sign * (eig[0] if sign < 0 else eig[-1]) / max(1.0, np.abs(block).max()))
    return float(worst)


def synthesize(plant: GeneralizedPlant, settings: SynthesisSettings, gamma_lower: float | None = None) -> SynthesisResult:
    """Minimise gamma over the vertices of P, back off, reconstruct the controller.

    Parameters
    ----------
    plant : GeneralizedPlant
        The LPV generalized plant (vertices of the box P).
    settings : SynthesisSettings
        Solver, tolerances, refinement and back-off (``synthesis:`` in config.yaml).
    gamma_lower : float, optional
        A known lower bound (the frozen-parameter LTI optimum); a ``gamma_opt`` below it
        is an error.

    Raises
    ------
    SynthesisError
        Infeasible LMIs, a failed solve, a point that fails the checks, or a gamma below
        the lower bound. The message names the system and kind.
    """
    what = f"{plant.system} ({plant.kind})"
    _check_structure(plant, what)
    started = time.perf_counter()
    (gamma_opt, _, _, T), history, solves = _min_gamma(plant, settings, what)
    if gamma_lower is not None and gamma_opt < gamma_lower * (1 - 10 * settings.check_tolerance):
        raise SynthesisError(
            f"{what}: gamma_opt = {gamma_opt:.6g} is below the frozen-parameter lower bound {gamma_lower:.6g}: "
            "the solver's answer cannot be right"
        )

    # back-off: the delivered controller, from well-conditioned X, Y in balanced coordinates
    gamma_delivered = gamma_opt * (1 + settings.backoff)
    coords = _transformed(plant, T)
    v = _new_variables(coords)
    size = cp.Variable(nonneg=True)
    n = coords.n_states
    constraints = _constraints(coords, v, gamma_delivered, settings.lmi_margin)
    constraints += [v.X << size * np.eye(n), v.Y << size * np.eye(n)]
    try:
        solves.append(_solve(cp.Problem(cp.Minimize(size), constraints), settings, f"{what}: back-off solve"))
    except SynthesisError as err:
        raise SynthesisError(f"{err} at gamma = {gamma_delivered:.6g} = (1 + backoff) gamma_opt; "
                             "with several scheduling variables the affine controller may need a larger backoff") from None
    point = _values(v)
    worst = _check_point(coords, point, gamma_delivered, settings.check_tolerance, f"{what}: back-off solve")

    controller, X, Y, M, N = _reconstruct(coords, point)
    reconstruction = _check_reconstruction(coords, controller, X, Y, M, N, gamma_delivered, settings, what)
    poles = np.concatenate([np.linalg.eigvals(a) for a in controller.Ak])
    info = {
        "gamma_history": history,
        "refinements": len(history) - 1,
        "solves": solves,
        "solver": settings.solver,
        "statuses": [s["status"] for s in solves],
        "lmi_max_relative_eigenvalue": worst,
        "reconstruction_max_relative_eigenvalue": reconstruction,
        "cond_I_minus_XY": float(np.linalg.cond(np.eye(n) - X @ Y)),
        "cond_X": float(np.linalg.cond(X)),
        "cond_Y": float(np.linalg.cond(Y)),
        "fastest_controller_pole": float(poles.real.min()),
        "slowest_controller_pole": float(poles.real.max()),
        "solve_seconds": time.perf_counter() - started,
        "backoff": settings.backoff,
    }
    # the controller's input-output map does not depend on the plant's state coordinates;
    # X, Y are returned in the original ones
    Ti = np.linalg.inv(T)
    return SynthesisResult(controller=controller, gamma=gamma_delivered, gamma_opt=gamma_opt,
                           X=Ti.T @ X @ Ti, Y=T @ Y @ T.T, info=info)


# --------------------------------------------------------------------------- reconstruction


def _reconstruct(plant: GeneralizedPlant, point: dict):
    """Controller matrices from the LMI variables, affine coefficient by coefficient.

    With ``M N' = I - X Y`` (balanced split of its SVD):
    ``Dk = Dhat``, ``Ck = (Chat - Dk Cy Y) M'^-1``, ``Bk = N^-1 (Bhat - X Bu Dk)``,
    ``Ak = N^-1 (Ahat - X (A + Bu Dk Cy) Y - N Bk Cy Y - X Bu Ck M') M'^-1``.
    Every term is affine in p, so the controller is affine in p too.
    """
    X, Y = (point[k] for k in ("X", "Y"))
    X, Y = (X + X.T) / 2, (Y + Y.T) / 2
    n = X.shape[0]
    U, s, Vt = np.linalg.svd(np.eye(n) - X @ Y)
    M, N = U * np.sqrt(s), Vt.T * np.sqrt(s)
    Mti, Ni = np.linalg.inv(M.T), np.linalg.inv(N)
    B2, C2 = plant.Bu, plant.Cy
    A_terms = [plant.A0, *plant.Ap]
    n_p = len(A_terms) - 1
    Dk = [point["Dhat"][j] for j in range(n_p + 1)]
    Ck = [(point["Chat"][j] - Dk[j] @ C2 @ Y) @ Mti for j in range(n_p + 1)]
    Bk = [Ni @ (point["Bhat"][j] - X @ B2 @ Dk[j]) for j in range(n_p + 1)]
    Ak = []
    for j in range(n_p + 1):  # each term is linear in (A, Ak, Bk, Ck, Dk): invert coefficient by coefficient
        term = point["Ahat"][j] - X @ A_terms[j] @ Y - X @ B2 @ Dk[j] @ C2 @ Y - N @ Bk[j] @ C2 @ Y \
            - X @ B2 @ Ck[j] @ M.T
        Ak.append(Ni @ term @ Mti)
    controller = LPVController(
        vertices=plant.vertices,
        Ak0=Ak[0], Akp=np.array(Ak[1:]).reshape(n_p, n, n),
        Bk0=Bk[0], Bkp=np.array(Bk[1:]).reshape(n_p, *Bk[0].shape),
        Ck0=Ck[0], Ckp=np.array(Ck[1:]).reshape(n_p, *Ck[0].shape),
        Dk0=Dk[0], Dkp=np.array(Dk[1:]).reshape(n_p, *Dk[0].shape),
    )
    return controller, X, Y, M, N


def closed_loop_lyapunov(X, Y, M, N) -> np.ndarray:
    """``X_cl = Pi2 Pi1^-1`` with ``Pi1 = [[Y, I], [M', 0]]``, ``Pi2 = [[I, X], [0, N']]``."""
    n = X.shape[0]
    Pi1 = np.block([[Y, np.eye(n)], [M.T, np.zeros((n, n))]])
    Pi2 = np.block([[np.eye(n), X], [np.zeros((n, n)), N.T]])
    Xcl = Pi2 @ np.linalg.inv(Pi1)
    return (Xcl + Xcl.T) / 2


def _check_reconstruction(plant, controller, X, Y, M, N, gamma, settings, what) -> float:
    """The closed loop of the reconstructed controller satisfies the bounded-real LMI with
    ``X_cl`` at every vertex (the change of variables, undone, must give back the LMI)."""
    from .analysis import bounded_real_lmi, closed_loop_matrices

    Xcl = closed_loop_lyapunov(X, Y, M, N)
    worst = -np.inf
    for vertex in plant.vertices:
        lmi = bounded_real_lmi(*closed_loop_matrices(plant, controller, vertex), Xcl, gamma)
        worst = max(worst, np.linalg.eigvalsh(lmi)[-1] / max(1.0, np.abs(lmi).max()))
    if worst > settings.reconstruction_tolerance:
        raise SynthesisError(
            f"{what}: the reconstructed controller does not satisfy the closed-loop LMI "
            f"(relative eigenvalue {worst:.3g} > {settings.reconstruction_tolerance:g}); I - XY is too ill-conditioned"
        )
    return float(worst)
