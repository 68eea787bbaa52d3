"""The config expression grammar: what it accepts, and that it refuses code."""

import pytest
import sympy as sp

from inclpv.expressions import ExpressionError, parse_expression, parse_transfer_function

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
        ("Piecewise((x, Abs(x) < 1), (1, x > 0 and y < 2), (0, True))",
         sp.Piecewise((x, sp.Abs(x) < 1), (1, (x > 0) & (y < 2)), (0, True))),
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
    ],
)
def test_refuses_everything_else(text, message):
    with pytest.raises(ExpressionError, match=message.replace("(", r"\(").replace(")", r"\)")):
        parse_expression(text, NAMES)


def test_refused_code_never_runs(tmp_path):
    marker = tmp_path / "ran"
    with pytest.raises(ExpressionError):
        parse_expression(f"__import__('pathlib').Path('{marker}').touch()", NAMES)
    assert not marker.exists()


def test_transfer_function_coefficients():
    num, den = parse_transfer_function("0.501*(s + 3)/(s + 2*pi)")
    assert num == pytest.approx([0.501, 1.503])
    assert den == pytest.approx([1.0, 2 * 3.141592653589793])
    assert parse_transfer_function("(s + 2*pi)/s") == ([1.0, pytest.approx(6.283185307179586)], [1.0, 0.0])
    assert parse_transfer_function(1.5) == ([1.5], [1.0])


@pytest.mark.parametrize("text, message", [("s**2/(s + 1)", "improper"), ("x/(s + 1)", "depends on"),
                                           ("sin(s)", "not rational")])
def test_transfer_function_refusals(text, message):
    with pytest.raises(ExpressionError, match=message):
        parse_transfer_function(text, {"x": x})
