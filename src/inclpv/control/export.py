"""Controller code for a target: a sampled controller (:mod:`inclpv.control.sampled`) as a
self-contained C99 source and header.

The code has no allocation, only doubles and fixed-size arrays, and the C standard library's
``math.h``. ``NAME_init`` zeroes the state; ``NAME_step`` takes one sample's measured state,
reference and input disturbance (the latter only where the controller uses it: the velocity
form's anti-windup, an ideal observer) and returns the command u. It computes what the Python
controller computes, in the same order:

* ψ, the plant's drift and the steady state by sympy's C printer: an equilibrium in closed
  form, or by Newton's method with the exact Jacobian (solved when the reference level
  changes), or a prefiltered reference's generator, integrated over the sample;
* ρ(x, x*) by Gauss–Legendre quadrature of ψ along the path (16 nodes);
* the controller's matrices at the scheduling, affine in it, discretized at every sample:
  ``exact`` by the matrix exponential of ``[[A, B], [0, 0]] Ts`` (Padé approximant of degree
  13 with scaling and squaring, as Higham 2005), ``tustin`` by one LU solve, ``euler`` directly;
  or, for a controller designed in discrete time (:func:`~inclpv.design.discrete_synthesis.synthesize_discrete`),
  its vertex matrices combined with the box's multilinear coordinates of the scheduling; M (LTI) is
  discretized here, once;
* the observer's step (Euler, Heun or RK4), the saturation, the computation delay and the
  anti-windup.

A comment block at the top states the design it came from.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import sympy as sp

from ..design.discretization import designed_in_discrete_time
from ..errors import ExportError
from .c import source
from .sampled import SampledIncremental, SampledStandard, SampledVelocity

__all__ = ["export_c", "GAUSS_NODES"]

#: Gauss-Legendre nodes of ρ(x, x*) in the generated code.
GAUSS_NODES = 16


def _array(name: str, values) -> str:
    flat = np.asarray(values, dtype=float).ravel()
    body = ", ".join(repr(float(v)) for v in flat) if flat.size else "0.0"
    return f"static const double {name}[{max(flat.size, 1)}] = {{{body}}};"


def _c(expr, symbols, what: str) -> str:
    """``expr`` in C with each symbol named by ``symbols`` (symbol -> C name)."""
    text = sp.ccode(sp.sympify(expr).xreplace({s: sp.Symbol(name) for s, name in symbols.items()}))
    if "Not supported" in text or "not supported" in text:
        raise ExportError(f"{what} = {expr} has no C form (sympy's C printer: {text.strip()})")
    return text


@dataclass(frozen=True)
class _Sizes:
    n: int
    n_u: int
    n_y: int
    n_p: int
    n_k: int
    n_m: int


#: Matrix products and the other helpers every exported controller uses.
HELPERS = source("helpers.c")


#: Compiled with ``-DINCLPV_SIGNALS`` (:func:`inclpv.compile_loop`), the step keeps the signals
#: a run logs (ψ at the measured state, ρ, x*, y*, d̂) ...
SIGNAL_STORE = source("signal_store.c")

#: ... and ``NAME_step_logged`` steps and writes them into one array.
STEP_LOGGED = source("step_logged.c")

FILTER_AND_LPV = source("filter_and_lpv.c")

POLYTOPIC = source("polytopic.c")


def _controller_arrays(lpv) -> list[str]:
    """The controller's constants: a continuous design's affine coefficients, or a discrete
    design's vertex matrices and the box they are combined on."""
    if not designed_in_discrete_time(lpv):
        return [
            _array("AK0", lpv.Ak0),
            _array("AKP", lpv.Akp),
            _array("BK0", lpv.Bk0),
            _array("BKP", lpv.Bkp),
            _array("CK0", lpv.Ck0),
            _array("CKP", lpv.Ckp),
            _array("DK0", lpv.Dk0),
            _array("DKP", lpv.Dkp),
        ]
    vertices = np.asarray(lpv.vertices, float)
    lower, upper = vertices.min(axis=0), vertices.max(axis=0)
    return [
        f"#define N_V {len(vertices)}",
        _array("AKV", lpv.Ak),
        _array("BKV", lpv.Bk),
        _array("CKD", lpv.Ck),
        _array("DKD", lpv.Dk),
        _array("P_LOWER", lower),
        _array("P_SPAN", np.where(upper > lower, upper - lower, 1.0)),
        _array("V_UPPER", (vertices > lower).astype(float)),
    ]


def _sizes(loop) -> _Sizes:
    K = loop.discrete
    plant = loop.plant
    n_p = K.continuous.lpv.vertices.shape[1]
    n_m = K.M.n if hasattr(K, "M") else 0
    return _Sizes(plant.n_states, plant.n_inputs, plant.n_outputs, n_p, K.continuous.lpv.n_states, n_m)


def _psi_function(name: str, psi, states) -> str:
    symbols = {s: f"x[{j}]" for j, s in enumerate(states)}
    body = (
        "\n".join(f"    p[{i}] = {_c(e, symbols, f'psi_{i}')};" for i, e in enumerate(psi)) or "    (void)x; (void)p;"
    )
    return f"static void {name}(const double *x, double *p) {{\n{body}\n}}\n"


def _drift_function(plant) -> str:
    states = list(plant.spec.state_symbols)
    symbols = {s: f"x[{j}]" for j, s in enumerate(states)}
    lines = []
    for i, f in enumerate(plant.drift):
        terms = " + ".join(f"({float(b)!r}) * u[{j}]" for j, b in enumerate(plant.B[i]) if b != 0)
        lines.append(f"    dx[{i}] = {_c(f, symbols, f'f_{i}')}{' + ' + terms if terms else ''};")
    return "static void plant_f(const double *x, const double *u, double *dx) {\n" + "\n".join(lines) + "\n}\n"


def _steady_function(steady, plant) -> str:
    """C of the steady-state generator: ``steady(zs, r, x_star, ubar)``, and for a prefiltered
    reference (generator states ``zs``: the filter F's, then the non-output plant states) its
    derivative ``steady_f(zs, dz)`` at the held reference ``gen_r``, as
    :meth:`inclpv.control.realization.SteadyState.evaluate`."""
    n = plant.n_states
    if steady.mode == "equilibrium" and steady.method == "newton":
        return _newton_steady(plant)
    if steady.mode == "prefiltered":
        F, j = steady.prefilter, steady.output_index
        others = [i for i in range(n) if i != j]
        B = np.asarray(steady.B, float).ravel()
        consts = [f"#define N_F {F.n}", _array("AF", F.A), _array("BF", F.B), _array("CF", F.C), _array("BG", B)]
        x_star = "\n".join(
            f"    x_star[{i}] = " + (f"y_star / {steady.output_gain!r};" if i == j else f"zs[N_F + {others.index(i)}];")
            for i in range(n)
        )
        dz = "\n".join(f"    dz[N_F + {k}] = f[{i}] + BG[{i}] * ubar[0];" for k, i in enumerate(others))
        return (
            "\n".join(consts)
            + f"""
static double gen_r[N_Y];
static void steady_all(const double *zs, const double *r, double *x_star, double *ubar, double *dz) {{
    static const double zero_u[N_U] = {{0}};
    double y_star = 0.0, dy_star = 0.0, f[N_X];
    for (int i = 0; i < N_F; ++i) {{
        double v = 0.0;
        for (int k = 0; k < N_F; ++k) v += AF[i * N_F + k] * zs[k];
        dz[i] = v + BF[i] * r[0];
    }}
    for (int k = 0; k < N_F; ++k) {{ y_star += CF[k] * zs[k]; dy_star += CF[k] * dz[k]; }}
{x_star}
    plant_f(x_star, zero_u, f);
    ubar[0] = (dy_star / {steady.output_gain!r} - f[{j}]) / BG[{j}];
{dz}
}}
static void steady(const double *zs, const double *r, double *x_star, double *ubar) {{
    double dz[N_S];
    steady_all(zs, r, x_star, ubar, dz);
}}
static void steady_f(const double *zs, double *dz) {{
    double x_star[N_X], ubar[N_U];
    steady_all(zs, gen_r, x_star, ubar, dz);
}}
"""
        )
    if steady.mode == "fixed":
        x_star, u_star = steady.equilibrium(None)
        lines = [f"    x_star[{i}] = {float(v)!r};" for i, v in enumerate(x_star)]
        lines += [f"    ubar[{i}] = {float(v)!r};" for i, v in enumerate(u_star)]
        lines.append("    (void)r;")
    elif steady.mode == "equilibrium" and hasattr(steady.equilibrium, "expressions"):
        r_symbols, x_exprs, u_exprs = steady.equilibrium.expressions
        symbols = {s: f"r[{k}]" for k, s in enumerate(r_symbols)}
        lines = [f"    x_star[{i}] = {_c(e, symbols, f'x*_{i}')};" for i, e in enumerate(x_exprs)]
        lines += [f"    ubar[{i}] = {_c(e, symbols, f'ubar*_{i}')};" for i, e in enumerate(u_exprs)]
    else:
        raise ExportError(
            f"the steady state of mode {steady.mode!r} ({steady.method}) has no C form: the export "
            "covers equilibria in closed form or by Newton's method, a fixed steady state and a "
            "prefiltered reference"
        )
    return (
        "static void steady(const double *zs, const double *r, double *x_star, double *ubar) {\n    (void)zs;\n"
        + "\n".join(lines)
        + "\n}\n"
    )


def _newton_steady(plant) -> str:
    """C of the equilibrium ``f(x*) + B ubar = 0``, ``C x* = r`` by Newton's method with the
    exact Jacobian ``[[df/dx, B], [C, 0]]``, as :func:`inclpv.control.realization._numerical_equilibrium`:
    a new reference level is solved from the last solution, then from ``(pinv(C) r, 0)``, and
    kept until the level changes."""
    from .realization import EQUILIBRIUM_TOLERANCE

    n, n_u = plant.n_states, plant.n_inputs
    symbols = {s: f"w[{j}]" for j, s in enumerate(plant.spec.state_symbols)}
    q = n + n_u
    entries = [
        f"    J[{i * q + j}] = {_c(plant.jacobian[i, j], symbols, f'df_{i}/dx_{j}')};"
        for i in range(n)
        for j in range(n)
        if plant.jacobian[i, j] != 0
    ]
    entries += [
        f"    J[{i * q + n + j}] = {float(plant.B[i, j])!r};"
        for i in range(n)
        for j in range(n_u)
        if plant.B[i, j] != 0
    ]
    entries += [
        f"    J[{(n + i) * q + j}] = {float(plant.C[i, j])!r};"
        for i in range(plant.n_outputs)
        for j in range(n)
        if plant.C[i, j] != 0
    ]
    return (
        _array("PINV_C", np.linalg.pinv(plant.C))
        + f"""
#define N_W (N_X + N_U)
static double eq_last[N_W], eq_r[N_Y], eq_w[N_W];
static int eq_known = 0;
static void eq_residual(const double *w, const double *r, double *F) {{
    plant_f(w, w + N_X, F);
    for (int i = 0; i < N_Y; ++i) {{
        double v = -r[i];
        for (int j = 0; j < N_X; ++j) v += C_Y[i * N_X + j] * w[j];
        F[N_X + i] = v;
    }}
}}
static void eq_jacobian(const double *w, double *J) {{
    memset(J, 0, sizeof(double) * N_W * N_W);
{chr(10).join(entries)}
}}
/* Newton from start; 1 where the residual ends below the tolerance */
static int eq_newton(const double *start, const double *r, double *w) {{
    double F[N_W], J[N_W * N_W], norm = HUGE_VAL;
    memcpy(w, start, sizeof(double) * N_W);
    for (int it = 0; it < 60; ++it) {{
        eq_residual(w, r, F);
        double now = 0.0, scale = 1.0, step = 0.0;
        for (int i = 0; i < N_W; ++i) {{ now = fmax(now, fabs(F[i])); scale = fmax(scale, 1.0 + fabs(w[i])); }}
        if (now == 0.0 || (now >= norm && now <= {EQUILIBRIUM_TOLERANCE!r} * scale)) break;  /* converged */
        norm = now;
        eq_jacobian(w, J);
        lu_solve(N_W, 1, J, F);
        for (int i = 0; i < N_W; ++i) {{ w[i] -= F[i]; step = fmax(step, fabs(F[i])); }}
        if (!isfinite(step)) return 0;
        if (step <= 1e-15 * scale) break;
    }}
    eq_residual(w, r, F);
    double worst = 0.0, scale = 1.0;
    for (int i = 0; i < N_W; ++i) {{ worst = fmax(worst, fabs(F[i])); scale = fmax(scale, 1.0 + fabs(w[i])); }}
    return worst <= {EQUILIBRIUM_TOLERANCE!r} * scale;
}}
static void steady(const double *zs, const double *r, double *x_star, double *ubar) {{
    (void)zs;
    int same = eq_known;
    for (int i = 0; i < N_Y; ++i) same = same && r[i] == eq_r[i];
    if (!same) {{
        double start[N_W] = {{0}};
        if (!eq_newton(eq_last, r, eq_w)) {{
            for (int i = 0; i < N_X; ++i) {{
                double v = 0.0;
                for (int j = 0; j < N_Y; ++j) v += PINV_C[i * N_Y + j] * r[j];
                start[i] = v;
            }}
            eq_newton(start, r, eq_w);  /* no equilibrium: the last iterate (the Python run stops here) */
        }}
        memcpy(eq_last, eq_w, sizeof(double) * N_W);
        memcpy(eq_r, r, sizeof(double) * N_Y);
        eq_known = 1;
    }}
    memcpy(x_star, eq_w, sizeof(double) * N_X);
    memcpy(ubar, eq_w + N_X, sizeof(double) * N_U);
}}
"""
    )


def _explicit_step(method: str, size: str, derivative: str, z: str) -> str:
    """C for one explicit step over TS of ``dz/dt = derivative(z)`` on the array ``z`` of
    ``size`` entries: forward Euler, Heun (``tustin``) or SUBSTEPS RK4 steps (``exact``), as
    :func:`inclpv.control.sampled._explicit`."""
    if method == "euler":
        return f"""    {{ double k1[{size}]; {derivative}({z}, k1);
      for (int i = 0; i < {size}; ++i) {z}[i] += TS * k1[i]; }}
"""
    if method == "tustin":
        return f"""    {{ double k1[{size}], k2[{size}], t[{size}]; {derivative}({z}, k1);
      for (int i = 0; i < {size}; ++i) t[i] = {z}[i] + TS * k1[i];
      {derivative}(t, k2);
      for (int i = 0; i < {size}; ++i) {z}[i] += 0.5 * TS * (k1[i] + k2[i]); }}
"""
    return f"""    for (int step = 0; step < SUBSTEPS; ++step) {{
      double h = TS / SUBSTEPS, k1[{size}], k2[{size}], k3[{size}], k4[{size}], t[{size}];
      {derivative}({z}, k1);
      for (int i = 0; i < {size}; ++i) t[i] = {z}[i] + 0.5 * h * k1[i];
      {derivative}(t, k2);
      for (int i = 0; i < {size}; ++i) t[i] = {z}[i] + 0.5 * h * k2[i];
      {derivative}(t, k3);
      for (int i = 0; i < {size}; ++i) t[i] = {z}[i] + h * k3[i];
      {derivative}(t, k4);
      for (int i = 0; i < {size}; ++i) {z}[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }}
"""


def export_c(loop, directory: str | Path, name: str = "controller", design: dict | None = None) -> tuple[Path, Path]:
    """Write ``NAME.c`` and ``NAME.h``: the sampled controller of ``loop`` as C99.

    Parameters
    ----------
    loop : ClosedLoop
        A sampled-data loop (``build_closed_loop(..., sampling=...)``): its discrete controller,
        plant model (the observer's), input weight W3 and saturation.
    directory : path
        Where the two files go.
    name : str
        The C identifier prefix and the file name.
    design : dict, optional
        What the comment block states of the design (system, kind, γ, the synthesis
        artifact's hash, ...).

    Returns
    -------
    (Path, Path)
        The source and the header.

    Raises
    ------
    ExportError
        A loop without sampling, a controller kind or steady state the export does not
        cover, or an expression without a C form.

    Examples
    --------
    >>> import tempfile, inclpv
    >>> spec = inclpv.load_system("duffing")
    >>> model = inclpv.derive_embedding(inclpv.NonlinearPlant.from_spec(spec), "standard")
    >>> lpv = inclpv.synthesize(inclpv.build_generalized_plant(spec, model)).controller
    >>> loop = inclpv.build_closed_loop(spec, "standard", lpv, spec.scenarios["disturbed"],
    ...                                 sampling=inclpv.Sampling(0.001))
    >>> with tempfile.TemporaryDirectory() as tmp:
    ...     source, header = export_c(loop, tmp, "duffing_standard")
    ...     "void duffing_standard_step(" in header.read_text()
    True
    """
    if loop.discrete is None:
        raise ExportError("export_c needs a sampled-data loop: build it with sampling=Sampling(Ts, ...)")
    K, plant, sampling = loop.discrete, loop.plant, loop.sampling
    if not name.isidentifier():
        raise ExportError(f"the name {name!r} is not a C identifier")
    sizes = _sizes(loop)
    states = list(plant.spec.state_symbols)
    lpv = K.continuous.lpv
    blocks: dict[str, int] = {}
    if isinstance(K, SampledStandard):
        kind, blocks = "standard", {"m": sizes.n_m, "k": sizes.n_k}
        psi = _psi_function("psi", tuple(plant.spec.embeddings["standard"].scheduling.values()), states)
    elif isinstance(K, SampledIncremental):
        kind = "incremental"
        c = K.continuous
        blocks = {
            "m": sizes.n_m,
            "k": sizes.n_k,
            "o": plant.n_states + plant.n_inputs if c.estimates else 0,
            "s": c.steady.n,
        }
        psi = _psi_function("psi", c.rho.psi, states)
    elif isinstance(K, SampledVelocity):
        kind = "velocity"
        blocks = {"k": sizes.n_k, "v": sizes.n_u, "a": sizes.n_u, "s": K.F.n if K.F is not None else 0}
        psi = _psi_function("psi", tuple(plant.spec.embeddings["incremental"].scheduling.values()), states)
    else:
        raise ExportError(f"no C export of a {type(K).__name__}")
    blocks["u_prev"] = sizes.n_u
    offsets, start = {}, 0
    for block, size in blocks.items():
        offsets[block], start = start, start + size
    n_z = max(start, 1)
    prefix = name.upper()
    if kind == "velocity":
        dn, dm, dp = sizes.n_k + sizes.n_u, sizes.n_y + sizes.n_u, sizes.n_u
    else:
        dn, dm, dp = sizes.n_k, sizes.n_y, sizes.n_u
    dn, dm, dp = max(dn, 1), max(dm, 1), max(dp, 1)
    design = dict(design or {})
    design.setdefault("system", plant.spec.name)
    design.setdefault("kind", kind)
    described = "\n".join(f" *   {key}: {value}" for key, value in design.items())
    limit = loop.limit
    designed = designed_in_discrete_time(lpv)
    kind_code = _kind_code(kind, K, loop, sizes, name, sampling)
    consts = [
        f"#define N_X {sizes.n}",
        f"#define N_U {sizes.n_u}",
        f"#define N_Y {sizes.n_y}",
        f"#define N_P {sizes.n_p}",
        f"#define N_K {sizes.n_k}",
        f"#define DN {dn}",
        f"#define DM {dm}",
        f"#define DP {dp}",
        f"#define DN2 {dn + dm}",
        "#define METHOD_EXACT 0",
        "#define METHOD_TUSTIN 1",
        "#define METHOD_EULER 2",
        f"#define METHOD METHOD_{sampling.method.upper()}",
        f"#define SUBSTEPS {int(sampling.substeps)}",
        f"#define DELAY {int(sampling.delay)}",
        f"#define HAS_LIMIT {int(limit is not None)}",
        f"#define DESIGNED {int(designed)}",
        f"#define NEEDS_LU {int(not designed or 'lu_solve(' in kind_code)}",
        f"#define USES_SATURATE {int(kind == 'velocity' or (kind == 'incremental' and K.continuous.estimates))}",
        *([f"static const double TS = {float(sampling.Ts)!r};"] if not designed or "TS" in kind_code else []),
        _array("C_Y", plant.C),
        *_controller_arrays(lpv),
    ]
    if kind != "standard":
        consts.append(_array("W3", loop.W3))
    if limit is not None and consts[-1] and (kind == "velocity" or (kind == "incremental" and K.continuous.estimates)):
        consts.append(_array("LIMIT", limit))
    if kind in ("standard", "incremental"):
        consts += [
            f"#define N_M {sizes.n_m}",
            _array("AM", K.M.A),
            _array("BM", K.M.B),
            _array("CM", K.M.C),
            _array("DM_", K.M.D),
        ]
    consts.append(f"#define N_S {blocks.get('s', 0)}")
    if kind == "velocity" and K.F is not None:
        F = K.continuous.prefilter
        consts += [
            _array("PF_A", K.F.A),
            _array("PF_B", K.F.B),
            _array("PF_C", K.F.C),
            _array("PF_D", K.F.D),
            _array("PF_REST", -np.linalg.solve(F.A, F.B)),
        ]
    if kind == "velocity":
        consts += [
            _array("M0", K.continuous.m0),
            _array("M1", K.continuous.m1),
            f"static const double K_AW = {float(K.continuous.anti_windup_gain)!r};",
        ]
    consts += [f"#define OFF_{b.upper()} {o}" for b, o in offsets.items()]
    how = "designed in discrete time" if designed else f"{sampling.method} discretization"
    parts = [
        f"/* {name}.c: generated by inclpv.export_c; do not edit.\n *\n * The {kind} LPV controller of "
        f"{plant.spec.name}, sampled at Ts = {sampling.Ts:g} s ({how}, delay "
        f"{sampling.delay} sample).\n{described}\n */",
        f'#include "{name}.h"',
        "#include <math.h>",
        "#include <string.h>",
        "",
        *consts,
        HELPERS,
        psi,
    ]
    parts += [SIGNAL_STORE, kind_code, STEP_LOGGED.replace("NAME", name)]
    source = "\n".join(parts) + "\n"
    header = (
        f"/* {name}.h: generated by inclpv.export_c.\n *\n{described}\n *   sampling time: {sampling.Ts!r} s"
        f"\n *   discretization: {how}\n */\n#ifndef {prefix}_H\n#define {prefix}_H\n\n"
        f"#define {prefix}_N_STATE {n_z}\n#define {prefix}_N_X {sizes.n}\n#define {prefix}_N_U {sizes.n_u}\n"
        f"#define {prefix}_N_Y {sizes.n_y}\n#define {prefix}_TS {float(sampling.Ts)!r}\n\n"
        f"typedef struct {{ double z[{prefix}_N_STATE]; }} {name}_state;\n\n"
        f"/* the controller at rest, for the plant at rest in x = 0 and the reference r0 ({prefix}_N_Y values) */\n"
        f"void {name}_init({name}_state *state, const double *r0);\n"
        f"/* one sample: x the measured state, r the reference, d the input disturbance (used only by the\n"
        f"   velocity form's anti-windup and an ideal observer); writes the command u and advances the state */\n"
        f"void {name}_step({name}_state *state, const double *x, const double *r, const double *d, double *u);\n"
        f"/* x: {prefix}_N_X values, r: {prefix}_N_Y, d and u: {prefix}_N_U */\n\n#endif\n"
    )
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    c_path, h_path = directory / f"{name}.c", directory / f"{name}.h"
    for path, text in ((c_path, source), (h_path, header)):
        tmp = path.with_suffix(path.suffix + ".tmp")
        tmp.write_text(text)
        tmp.replace(path)
    return c_path, h_path


def _kind_code(kind: str, K, loop, sizes: _Sizes, name: str, sampling) -> str:
    rest = "    (void)r0;\n"
    if kind == "velocity" and K.F is not None:  # the prefilter at rest at r0 (the continuous rest point)
        rest = (
            "    for (int i = 0; i < N_S; ++i) {\n        double v = 0.0;\n"
            "        for (int j = 0; j < N_Y; ++j) v += PF_REST[i * N_Y + j] * r0[j];\n"
            "        state->z[OFF_S + i] = v;\n    }\n"
        )
    init = (
        f"void {name}_init({name}_state *state, const double *r0) {{\n    memset(state, 0, sizeof(*state));\n{rest}}}\n"
    )
    designed = designed_in_discrete_time(K.continuous.lpv)
    common = (
        "    double y[N_Y];\n"
        if designed
        else "    double y[N_Y], Ak[N_K * N_K + 1], Bk[N_K * N_Y + 1], Ck[N_U * N_K + 1], Dk[N_U * N_Y + 1];\n"
    )
    common += "    mat_mul(N_Y, N_X, 1, C_Y, x, y);\n"

    def lpv_at(p: str) -> str:
        return (
            f"    affine(N_K * N_K, AK0, AKP, {p}, Ak); affine(N_K * N_Y, BK0, BKP, {p}, Bk);\n"
            f"    affine(N_U * N_K, CK0, CKP, {p}, Ck); affine(N_U * N_Y, DK0, DKP, {p}, Dk);\n"
        )

    def at_sample(p: str) -> str:
        """The discrete controller's matrices at the scheduling ``p``: a continuous design's
        discretized, a discrete design's interpolated between its vertices."""
        declared = "    double Ad[DN * DN], Bd[DN * DM], Cd[DP * DN], Dd[DP * DM];\n"
        if designed:
            return declared + f"    polytopic({p}, Ad, Bd, Cd, Dd);\n"
        return lpv_at(p) + declared + "    discretize(N_K, N_Y, N_U, Ak, Bk, Ck, Dk, Ad, Bd, Cd, Dd);\n"

    body_prefix = FILTER_AND_LPV + (POLYTOPIC if designed else "")

    if kind == "standard":
        body = (
            body_prefix
            + f"""
void {name}_step({name}_state *state, const double *x, const double *r, const double *d, double *u) {{
    double *z = state->z, *m = z + OFF_M, *k = z + OFF_K;
{common}    double e[N_Y], du[N_Y], p[N_P + 1];
    (void)d;
    for (int i = 0; i < N_Y; ++i) e[i] = r[i] - y[i];
    filter_output(m, e, du);
    psi(x, p);
    LOG(sig_p, p, N_P);
{at_sample("p")}    for (int i = 0; i < N_U; ++i) u[i] = 0.0;
    lpv_output(Cd, Dd, k, du, u);
    filter_and_lpv_update(m, k, e, du, Ad, Bd);
    memcpy(z + OFF_U_PREV, u, sizeof(double) * N_U);
}}
"""
        )
        return init + body
    if kind == "incremental":
        c = K.continuous
        lam, w = np.polynomial.legendre.leggauss(GAUSS_NODES)
        lam, w = (lam + 1) / 2, w / 2
        fixed = c.steady.mode == "fixed"
        observed = c.estimates
        ideal = c.observer is not None and c.observer.ideal
        nodes = [
            _array("GL_NODES", lam),
            _array("GL_WEIGHTS", w),
            f"#define N_GL {GAUSS_NODES}",
            _drift_function(loop.plant),
            _steady_function(c.steady, loop.plant),
        ]
        if fixed:
            nodes.append(_array("R_FIXED", c.steady.reference))
        if observed:
            nodes.append(_array("L_OBS", c.observer.L))
            nodes.append("""static double obs_u[N_U], obs_y[N_Y];
static void observer_f(const double *o, double *dz) {
    double v[N_U], yh[N_Y];
    for (int i = 0; i < N_U; ++i) v[i] = saturate(obs_u[i] + W3[i] * o[N_X + i], i);
    plant_f(o, v, dz);
    for (int i = 0; i < N_U; ++i) dz[N_X + i] = 0.0;
    mat_mul(N_Y, N_X, 1, C_Y, o, yh);
    for (int i = 0; i < N_X + N_U; ++i)
        for (int j = 0; j < N_Y; ++j) dz[i] += L_OBS[i * N_Y + j] * (obs_y[j] - yh[j]);
}
""")
        d_hat = "z + OFF_O + N_X" if observed else ("d" if ideal else "zero_u")
        observer_update = ""
        if observed:
            observer_update = (
                "    memcpy(obs_u, applied, sizeof(double) * N_U);\n"
                "    memcpy(obs_y, y, sizeof(double) * N_Y);\n"
                + _explicit_step(sampling.method, "N_X + N_U", "observer_f", "(z + OFF_O)")
            )
        if c.steady.n:
            observer_update += "    memcpy(gen_r, r, sizeof(double) * N_Y);\n" + _explicit_step(
                sampling.method, "N_S", "steady_f", "(z + OFF_S)"
            )
        body = (
            body_prefix
            + "\n".join(nodes)
            + f"""
void {name}_step({name}_state *state, const double *x, const double *r, const double *d, double *u) {{
    double *z = state->z, *m = z + OFF_M, *k = z + OFF_K;
    static const double zero_u[N_U] = {{0}};
{common}    double x_star[N_X], ubar[N_U], y_star[N_Y], e[N_Y], du[N_Y], p[N_P + 1], rho[N_P + 1];
    const double *dh = {d_hat};
    (void)d; (void)zero_u;
    steady(z + OFF_S, r, x_star, ubar);
    mat_mul(N_Y, N_X, 1, C_Y, x_star, y_star);
    for (int i = 0; i < N_Y; ++i) e[i] = y_star[i] - y[i]{" + (r[i] - R_FIXED[i])" if fixed else ""};
    filter_output(m, e, du);
    for (int i = 0; i < N_P; ++i) rho[i] = 0.0;
    for (int g = 0; g < N_GL; ++g) {{
        double xs[N_X];
        for (int i = 0; i < N_X; ++i) xs[i] = x_star[i] + GL_NODES[g] * (x[i] - x_star[i]);
        psi(xs, p);
        for (int i = 0; i < N_P; ++i) rho[i] += GL_WEIGHTS[g] * p[i];
    }}
#ifdef INCLPV_SIGNALS
    psi(x, sig_p);
#endif
    LOG(sig_rho, rho, N_P); LOG(sig_x_star, x_star, N_X); LOG(sig_y_star, y_star, N_Y); LOG(sig_d_hat, dh, N_U);
{at_sample("rho")}    for (int i = 0; i < N_U; ++i) u[i] = ubar[i] - W3[i] * dh[i];
    lpv_output(Cd, Dd, k, du, u);
    double applied[N_U];
    memcpy(applied, DELAY ? z + OFF_U_PREV : u, sizeof(double) * N_U);
    filter_and_lpv_update(m, k, e, du, Ad, Bd);
{observer_update}    memcpy(z + OFF_U_PREV, u, sizeof(double) * N_U);
}}
"""
        )
        return init + body
    # velocity: (zeta, eta) with inputs (e, sat(v) - v); e from the prefiltered reference, if any
    prefiltered, prefilter_update = "    for (int i = 0; i < N_Y; ++i) e[i] = r[i] - y[i];\n", ""
    if K.F is not None:
        prefiltered = """    double *zs = z + OFF_S, rf[N_Y];
    for (int i = 0; i < N_Y; ++i) {
        double v = 0.0;
        for (int j = 0; j < N_S; ++j) v += PF_C[i * N_S + j] * zs[j];
        for (int j = 0; j < N_Y; ++j) v += PF_D[i * N_Y + j] * r[j];
        rf[i] = v;
    }
    for (int i = 0; i < N_Y; ++i) e[i] = rf[i] - y[i];
"""
        prefilter_update = """    {
        double t2[N_S + 1];
        for (int i = 0; i < N_S; ++i) {
            double v = 0.0;
            for (int j = 0; j < N_S; ++j) v += PF_A[i * N_S + j] * zs[j];
            for (int j = 0; j < N_Y; ++j) v += PF_B[i * N_Y + j] * r[j];
            t2[i] = v;
        }
        memcpy(zs, t2, sizeof(double) * N_S);
    }
"""
    body = f"""void {name}_step({name}_state *state, const double *x, const double *r, const double *d, double *u) {{
    double *z = state->z, *kz = z + OFF_K, *eta = z + OFF_V, *aw = z + OFF_A;
{common}    double e[N_Y], p[N_P + 1];
{prefiltered}    psi(x, p);
    LOG(sig_p, p, N_P);
{lpv_at("p")}    enum {{ NS = N_K + N_U, NI = N_Y + N_U }};
    double A[NS * NS], B[NS * NI], C[N_U * NS], D[N_U * NI], AB[N_K * N_Y + 1], CB[N_U * N_Y + 1];
    memset(A, 0, sizeof A); memset(B, 0, sizeof B); memset(C, 0, sizeof C); memset(D, 0, sizeof D);
    mat_mul(N_K, N_K, N_Y, Ak, Bk, AB);
    mat_mul(N_U, N_K, N_Y, Ck, Bk, CB);
    for (int i = 0; i < N_K; ++i) for (int j = 0; j < N_K; ++j) A[i * NS + j] = Ak[i * N_K + j];
    for (int i = 0; i < N_U; ++i) for (int j = 0; j < N_K; ++j) A[(N_K + i) * NS + j] = Ck[i * N_K + j];
    for (int i = 0; i < N_K; ++i)
        for (int j = 0; j < N_Y; ++j) B[i * NI + j] = AB[i * N_Y + j] * M0[j] + Bk[i * N_Y + j] * M1[j];
    for (int i = 0; i < N_U; ++i) {{
        for (int j = 0; j < N_Y; ++j) B[(N_K + i) * NI + j] = CB[i * N_Y + j] * M0[j] + Dk[i * N_Y + j] * M1[j];
        B[(N_K + i) * NI + N_Y + i] = K_AW;
        C[i * NS + N_K + i] = 1.0;
        for (int j = 0; j < N_Y; ++j) D[i * NI + j] = Dk[i * N_Y + j] * M0[j];
    }}
    double Ad[DN * DN], Bd[DN * DM], Cd[DP * DN], Dd[DP * DM], in[NI], s[NS], t[NS];
    discretize(NS, NI, N_U, A, B, C, D, Ad, Bd, Cd, Dd);
    for (int i = 0; i < N_Y; ++i) in[i] = e[i];
    for (int i = 0; i < N_U; ++i) in[N_Y + i] = aw[i];
    for (int i = 0; i < N_K; ++i) s[i] = kz[i];
    for (int i = 0; i < N_U; ++i) s[N_K + i] = eta[i];
    for (int i = 0; i < N_U; ++i) {{
        double v = 0.0;
        for (int j = 0; j < NS; ++j) v += Cd[i * NS + j] * s[j];
        for (int j = 0; j < NI; ++j) v += Dd[i * NI + j] * in[j];
        u[i] = v;
    }}
    double applied[N_U];
    memcpy(applied, DELAY ? z + OFF_U_PREV : u, sizeof(double) * N_U);
    for (int i = 0; i < NS; ++i) {{
        double v = 0.0;
        for (int j = 0; j < NS; ++j) v += Ad[i * NS + j] * s[j];
        for (int j = 0; j < NI; ++j) v += Bd[i * NI + j] * in[j];
        t[i] = v;
    }}
    memcpy(kz, t, sizeof(double) * N_K);
    memcpy(eta, t + N_K, sizeof(double) * N_U);
    for (int i = 0; i < N_U; ++i) {{ double v = applied[i] + W3[i] * d[i]; aw[i] = saturate(v, i) - v; }}
{prefilter_update}    memcpy(z + OFF_U_PREV, u, sizeof(double) * N_U);
}}
"""
    return init + body


def artifact_hash(path: str | Path) -> str:
    """SHA-256 of a file (the synthesis artifact a controller comes from), for the comment block."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()
