"""Safe parsing of the mathematical expressions written in the YAML configuration.

Expressions in config files are *data*, not code: they are parsed with :mod:`ast` and
translated node by node into :mod:`sympy` objects from a whitelist. Nothing is ever
passed to ``eval``, ``exec`` or ``sympify``. Allowed are numbers, the names the caller
declares (states, input, parameters, scheduling variables), the constants ``pi`` and
``E``, the operators ``+ - * / **`` and unary minus, and calls of the functions in
:data:`FUNCTIONS`. ``Piecewise((expr, condition), ..., (expr, True))`` may use the
comparisons ``< <= > >=`` and ``and``/``or`` in its conditions.
"""

from __future__ import annotations

import ast
import math
from collections.abc import Mapping

import sympy as sp

from ..errors import ConfigError

__all__ = ["FUNCTIONS", "CONSTANTS", "parse_expression", "parse_transfer_function"]

#: Functions an expression may call, by the name used in the config.
FUNCTIONS = {
    "sin": sp.sin,
    "cos": sp.cos,
    "tan": sp.tan,
    "asin": sp.asin,
    "acos": sp.acos,
    "atan": sp.atan,
    "sinh": sp.sinh,
    "cosh": sp.cosh,
    "tanh": sp.tanh,
    "exp": sp.exp,
    "log": sp.log,
    "sqrt": sp.sqrt,
    "Abs": sp.Abs,
    "sign": sp.sign,
    "Min": sp.Min,
    "Max": sp.Max,
    "sinc": sp.sinc,
    "Piecewise": sp.Piecewise,
}

#: Named constants an expression may use.
CONSTANTS = {"pi": sp.pi, "E": sp.E}

MAX_LENGTH = 4000
MAX_NUMERIC_EXPONENT = 64

_BINARY = {
    ast.Add: lambda a, b: a + b,
    ast.Sub: lambda a, b: a - b,
    ast.Mult: lambda a, b: a * b,
    ast.Div: lambda a, b: a / b,
    ast.Pow: lambda a, b: a**b,
}
_COMPARE = {ast.Lt: sp.Lt, ast.LtE: sp.Le, ast.Gt: sp.Gt, ast.GtE: sp.Ge}


def parse_expression(text: str | int | float, names: Mapping[str, sp.Basic]) -> sp.Expr:
    """Parse ``text`` into a sympy expression over the declared ``names``.

    Parameters
    ----------
    text : str or number
        The expression as written in the config, e.g. ``"(-k1*q - k2*q**3 + F)/m"``.
    names : mapping
        The symbols (or values) the expression may refer to, by name.

    Raises
    ------
    ConfigError
        If the text does not parse, or uses a name, operator or construct outside the
        whitelist. The message says which.
    """
    if isinstance(text, bool):
        raise ConfigError(f"expected an expression, got the boolean {text!r}")
    if isinstance(text, (int, float)):
        return _number(text)
    if not isinstance(text, str):
        raise ConfigError(f"expected an expression string, got {type(text).__name__}")
    if len(text) > MAX_LENGTH:
        raise ConfigError(f"expression longer than {MAX_LENGTH} characters")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except SyntaxError as err:
        raise ConfigError(f"{text!r} does not parse: {err.msg}") from None
    except RecursionError:
        raise ConfigError(f"{text[:40]!r}... is nested too deeply") from None
    clashes = set(names) & (set(FUNCTIONS) | set(CONSTANTS))
    if clashes:
        raise ConfigError(f"names {sorted(clashes)} are reserved for functions/constants")
    try:
        return _Translator(names, text).visit(tree.body)
    except RecursionError:
        raise ConfigError(f"{text[:40]!r}... is nested too deeply") from None


def parse_transfer_function(text: str | int | float, names: Mapping[str, sp.Basic] | None = None):
    """Parse a rational transfer function in ``s`` into (numerator, denominator) coefficients.

    ``"0.501*(s + 3)/(s + 2*pi)"`` gives ``([0.501, 1.503], [1.0, 6.283...])``, highest
    power first, normalised to a monic denominator. The function must be proper.
    """
    s = sp.Symbol("s")
    scope = dict(names or {})
    scope["s"] = s
    expr = parse_expression(text, scope)
    free = expr.free_symbols - {s}
    if free:
        raise ConfigError(f"transfer function {text!r} depends on {sorted(map(str, free))} besides s")
    num, den = sp.fraction(sp.cancel(sp.together(expr)))
    try:
        num_poly, den_poly = sp.Poly(num, s), sp.Poly(den, s)
    except sp.PolynomialError:
        raise ConfigError(f"transfer function {text!r} is not rational in s") from None
    if den_poly.is_zero:
        raise ConfigError(f"transfer function {text!r} has a zero denominator")
    if num_poly.degree() > den_poly.degree():
        raise ConfigError(f"transfer function {text!r} is improper (numerator degree > denominator degree)")
    lead = float(den_poly.LC())
    num_c = [float(c) / lead for c in num_poly.all_coeffs()]
    den_c = [float(c) / lead for c in den_poly.all_coeffs()]
    return num_c, den_c


def _number(value: int | float) -> sp.Expr:
    return sp.Integer(value) if isinstance(value, int) else sp.Float(value)


class _Translator:
    """Walks an :mod:`ast` tree and builds the sympy expression, refusing anything else."""

    def __init__(self, names: Mapping[str, sp.Basic], text: str):
        self.names = names
        self.text = text

    def reject(self, node: ast.AST, what: str) -> ConfigError:
        return ConfigError(f"{self.text!r}: {what} is not allowed in an expression")

    def visit(self, node: ast.AST, condition: bool = False):
        method = getattr(self, f"visit_{type(node).__name__}", None)
        if method is None:
            raise self.reject(node, _describe(node))
        if not condition:
            return method(node)
        if isinstance(node, (ast.Compare, ast.BoolOp)) or (isinstance(node, ast.Constant) and node.value is True):
            return method(node, True)
        raise ConfigError(
            f"{self.text!r}: a Piecewise condition must be a comparison, an and/or of comparisons, or True"
        )

    def visit_Constant(self, node: ast.Constant, condition: bool = False):
        if isinstance(node.value, bool):
            if condition and node.value is True:
                return sp.true
            raise self.reject(node, f"the boolean {node.value}")
        if isinstance(node.value, (int, float)):
            if isinstance(node.value, float) and not math.isfinite(node.value):
                raise self.reject(node, f"the non-finite number {node.value}")
            return _number(node.value)
        raise self.reject(node, f"the literal {node.value!r}")

    def visit_Name(self, node: ast.Name):
        if node.id in self.names:
            return self.names[node.id]
        if node.id in CONSTANTS:
            return CONSTANTS[node.id]
        if node.id in FUNCTIONS:
            raise ConfigError(f"{self.text!r}: function {node.id!r} must be called")
        allowed = ", ".join(sorted(self.names)) or "none"
        raise ConfigError(f"{self.text!r}: unknown name {node.id!r} (declared names: {allowed})")

    def visit_BinOp(self, node: ast.BinOp):
        op = _BINARY.get(type(node.op))
        if op is None:
            raise self.reject(node, f"the operator {type(node.op).__name__}")
        left, right = self.visit(node.left), self.visit(node.right)
        if isinstance(node.op, ast.Pow) and right.is_Number and abs(right) > MAX_NUMERIC_EXPONENT:
            raise ConfigError(f"{self.text!r}: exponent {right} exceeds {MAX_NUMERIC_EXPONENT}")
        if isinstance(node.op, ast.Div) and right == 0:
            raise ConfigError(f"{self.text!r}: division by zero")
        return op(left, right)

    def visit_UnaryOp(self, node: ast.UnaryOp):
        if isinstance(node.op, ast.USub):
            return -self.visit(node.operand)
        if isinstance(node.op, ast.UAdd):
            return self.visit(node.operand)
        raise self.reject(node, f"the operator {type(node.op).__name__}")

    def visit_Call(self, node: ast.Call):
        if not isinstance(node.func, ast.Name):
            raise self.reject(node.func, _describe(node.func))
        if node.func.id not in FUNCTIONS:
            raise ConfigError(
                f"{self.text!r}: calling {node.func.id!r} is not allowed "
                f"(allowed functions: {', '.join(sorted(FUNCTIONS))})"
            )
        if node.keywords or any(isinstance(a, ast.Starred) for a in node.args):
            raise self.reject(node, "keyword or starred arguments")
        if node.func.id == "Piecewise":
            return self.piecewise(node)
        args = [self.visit(a) for a in node.args]
        try:
            return FUNCTIONS[node.func.id](*args)
        except (TypeError, ValueError) as err:
            raise ConfigError(f"{self.text!r}: bad arguments to {node.func.id}: {err}") from None

    def piecewise(self, node: ast.Call):
        pieces = []
        for arg in node.args:
            if not isinstance(arg, ast.Tuple) or len(arg.elts) != 2:
                raise ConfigError(f"{self.text!r}: Piecewise takes (expression, condition) pairs")
            pieces.append((self.visit(arg.elts[0]), self.visit(arg.elts[1], condition=True)))
        if not pieces:
            raise ConfigError(f"{self.text!r}: Piecewise needs at least one (expression, condition) pair")
        if pieces[-1][1] is not sp.true:
            raise ConfigError(f"{self.text!r}: the last Piecewise condition must be True (a default)")
        return sp.Piecewise(*pieces)

    def visit_Compare(self, node: ast.Compare, condition: bool = False):
        if not condition:
            raise self.reject(node, "a comparison outside a Piecewise condition")
        terms = [self.visit(node.left)] + [self.visit(c) for c in node.comparators]
        parts = []
        for op, a, b in zip(node.ops, terms[:-1], terms[1:]):
            relation = _COMPARE.get(type(op))
            if relation is None:
                raise self.reject(node, f"the comparison {type(op).__name__}")
            parts.append(relation(a, b))
        return sp.And(*parts)

    def visit_BoolOp(self, node: ast.BoolOp, condition: bool = False):
        if not condition:
            raise self.reject(node, "'and'/'or' outside a Piecewise condition")
        values = [self.visit(v, condition=True) for v in node.values]
        return sp.And(*values) if isinstance(node.op, ast.And) else sp.Or(*values)


def _describe(node: ast.AST) -> str:
    kinds = {
        "Attribute": "attribute access",
        "Subscript": "subscripting",
        "Lambda": "a lambda",
        "Tuple": "a tuple",
        "List": "a list",
        "Dict": "a dict",
        "Compare": "a comparison",
        "IfExp": "an if-expression",
        "NamedExpr": "an assignment expression",
        "JoinedStr": "an f-string",
        "ListComp": "a comprehension",
        "GeneratorExp": "a generator",
        "Starred": "a starred expression",
    }
    return kinds.get(type(node).__name__, f"the construct {type(node).__name__}")
