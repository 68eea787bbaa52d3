"""The config expression grammar: what it accepts, and that it refuses code."""

import pytest
import sympy as sp

from inclpv.errors import ConfigError
from inclpv.model.expressions import parse_expression, parse_transfer_function

x, y = sp.symbols("x y", real=True)
NAMES = {"x": x, "y": y, "k": sp.Float(2.0)}


@pytest.mark.parametrize(
    "text, expected",
    [
        ("x**2 + 3*y", x**2 + 3 * y),
        ("-k*x/2", -1.0 * x),
        ("sin(x)*cos(y) - exp(-x)", sp.sin(x) * sp.cos(y) - sp.exp(-x)),
        ("5/3", sp.Rational(5, 3)),
        ("2*pi", 2 * sp.pi),
        ("sinc(x)", sp.sinc(x)),
        (
            "Piecewise((x, Abs(x) < 1), (1, x > 0 and y < 2), (0, True))",
            sp.Piecewise((x, sp.Abs(x) < 1), (1, (x > 0) & (y < 2)), (0, True)),
        ),
        (1.5, sp.Float(1.5)),
    ],
)
def test_accepts_the_whitelisted_grammar(text, expected):
    assert sp.simplify(parse_expression(text, NAMES) - expected) == 0


@pytest.mark.parametrize(
    "text, message",
    [
        ("__import__('os')", "calling '__import__' is not allowed"),
        ("__import__('os').system('true')", "attribute access is not allowed"),
        ("x.real", "attribute access is not allowed"),
        ("x[0]", "subscripting is not allowed"),
        ("(lambda: 1)()", "a lambda is not allowed"),
        ("lambda: 1", "a lambda is not allowed"),
        ("open('/etc/passwd')", "calling 'open' is not allowed"),
        ("z + 1", "unknown name 'z'"),
        ("x +", "does not parse"),
        ("2**10**10", "exponent"),
        ("x < 1", "comparison outside a Piecewise"),
        ("'text'", "literal"),
        ("x if y else 1", "if-expression"),
        ("Piecewise((x, x > 0))", "last Piecewise condition must be True"),
        ("sin", "must be called"),
        ("x // 2", "operator FloorDiv"),
        ("1/0", "division by zero"),
        # comprehensions, containers, starred and keyword arguments, other calls and syntax
        ("[v for v in x]", "a comprehension is not allowed"),
        ("(v for v in y)", "a generator is not allowed"),
        ("{v for v in y}", "the construct SetComp is not allowed"),
        ("{x: 1}", "a dict is not allowed"),
        ("[1, 2]", "a list is not allowed"),
        ("(1, 2)", "a tuple is not allowed"),
        ("sin(*[x])", "keyword or starred arguments is not allowed"),
        ("sin(x=1)", "keyword or starred arguments is not allowed"),
        ("Max(x, key=y)", "keyword or starred arguments is not allowed"),
        ("x.__class__", "attribute access is not allowed"),
        ("globals()", "calling 'globals' is not allowed"),
        ("eval('1')", "calling 'eval' is not allowed"),
        ("sin(x)(y)", "the construct Call is not allowed"),
        ("x @ y", "the operator MatMult is not allowed"),
        ("not x", "the operator Not is not allowed"),
        ("x and y", "'and'/'or' outside a Piecewise condition"),
        ("x is y", "a comparison outside a Piecewise condition"),
        ("(x := 1)", "an assignment expression is not allowed"),
        ("f'{x}'", "an f-string is not allowed"),
        ("b'x'", "the literal b'x' is not allowed"),
        ("...", "the literal Ellipsis is not allowed"),
        ("True", "the boolean True is not allowed"),
        ("1e400", "the non-finite number inf is not allowed"),
        ("x ** y ** 2 ** 99", "exponent 99 exceeds"),
    ],
)
def test_refuses_everything_else(text, message):
    with pytest.raises(ConfigError, match=message.replace("(", r"\(").replace(")", r"\)")) as info:
        parse_expression(text, NAMES)
    assert str(info.value).count("\n") == 0  # one message, one line


@pytest.mark.parametrize("text", ["x", "1", 2, 0.5, "pi", "x*y - k", "Piecewise((x, x > 0), (0, True))", "sinc(x)"])
def test_always_returns_a_sympy_expression(text):
    assert isinstance(parse_expression(text, NAMES), sp.Expr)


def test_refused_code_never_runs(tmp_path):
    marker = tmp_path / "ran"
    with pytest.raises(ConfigError):
        parse_expression(f"__import__('pathlib').Path('{marker}').touch()", NAMES)
    assert not marker.exists()


def test_transfer_function_coefficients():
    num, den = parse_transfer_function("0.501*(s + 3)/(s + 2*pi)")
    assert num == pytest.approx([0.501, 1.503])
    assert den == pytest.approx([1.0, 2 * 3.141592653589793])
    assert parse_transfer_function("(s + 2*pi)/s") == ([1.0, pytest.approx(6.283185307179586)], [1.0, 0.0])
    assert parse_transfer_function(1.5) == ([1.5], [1.0])


@pytest.mark.parametrize(
    "text, message", [("s**2/(s + 1)", "improper"), ("x/(s + 1)", "depends on"), ("sin(s)", "not rational")]
)
def test_transfer_function_refusals(text, message):
    with pytest.raises(ConfigError, match=message):
        parse_transfer_function(text, {"x": x})
