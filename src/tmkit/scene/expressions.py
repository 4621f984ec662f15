"""Evaluate scene-file expressions: numbers, vectors, defs and arithmetic.

Values are floats or tuples of floats (vectors). Operators: ``+ - * / ^`` on numbers;
``+``/``-`` on vectors of equal length; ``*`` of a number and a vector; ``/`` of a
vector by a number. Names are earlier defs or the constants below.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from types import MappingProxyType

from tmkit.errors import one_of
from tmkit.scene.errors import SceneError
from tmkit.scene.syntax import Binary, Expr, Name, Number, String, Unary, Vector

Value = float | tuple[float, ...]

#: Constants every scene file can use. ``pi`` and ``π`` cannot be redefined; the unit
#: names can (files written for the original often ``def cm 0.01;`` themselves).
CONSTANTS: Mapping[str, float] = MappingProxyType(
    {"pi": math.pi, "π": math.pi, "deg": math.pi / 180.0, "cm": 0.01, "mm": 0.001}
)
FIXED_CONSTANTS = frozenset({"pi", "π"})


def evaluate(expr: Expr, defs: Mapping[str, Value]) -> Value:
    """The value of ``expr`` with ``defs`` (earlier definitions) in scope."""
    if isinstance(expr, Number):
        return expr.value
    if isinstance(expr, Name):
        if expr.name in defs:
            return defs[expr.name]
        if expr.name in CONSTANTS:
            return CONSTANTS[expr.name]
        hint = ""
        if "-" in expr.name:
            hint = " (a '-' inside a name is part of the name; write 'a - b' to subtract)"
        raise SceneError(
            f"undefined name '{expr.name}'{hint}",
            location=expr.span.location(),
            expected=one_of([*defs, *CONSTANTS]),
        )
    if isinstance(expr, String):
        raise SceneError(
            "a string cannot be used in arithmetic",
            location=expr.span.location(),
            expected="a number or a vector",
        )
    if isinstance(expr, Vector):
        items = []
        for item in expr.items:
            value = evaluate(item, defs)
            if isinstance(value, tuple):
                raise SceneError(
                    "a vector cannot hold a vector",
                    location=item.span.location(),
                    expected="a number",
                )
            items.append(value)
        return tuple(items)
    if isinstance(expr, Unary):
        operand = evaluate(expr.operand, defs)
        if expr.operator == "+":
            return operand
        return tuple(-v for v in operand) if isinstance(operand, tuple) else -operand
    # A chain such as 1 + 2 + 3 + ... nests to the left as long as it is: walk down its
    # left side in a loop (not by recursion), then apply the operators from the inside.
    chain: list[Binary] = []
    inner: Expr = expr
    while isinstance(inner, Binary):
        chain.append(inner)
        inner = inner.left
    value = evaluate(inner, defs)
    for binary in reversed(chain):
        value = _binary(binary, value, evaluate(binary.right, defs))
    return value


def _binary(expr: Binary, left: Value, right: Value) -> Value:
    op = expr.operator
    if isinstance(left, float) and isinstance(right, float):
        if op == "+":
            return left + right
        if op == "-":
            return left - right
        if op == "*":
            return left * right
        if op == "/":
            if right == 0.0:
                raise _fail(expr, "division by zero", "a divisor other than 0")
            return left / right
        try:
            result = math.pow(left, right)
        except (ValueError, OverflowError):
            raise _fail(expr, f"{left:g} ^ {right:g} has no real value", "a valid power") from None
        return result
    if isinstance(left, tuple) and isinstance(right, tuple) and op in "+-":
        if len(left) != len(right):
            raise _fail(
                expr, f"vectors of lengths {len(left)} and {len(right)}", "vectors of one length"
            )
        sign = 1.0 if op == "+" else -1.0
        return tuple(a + sign * b for a, b in zip(left, right, strict=True))
    if op == "*" and isinstance(left, float) and isinstance(right, tuple):
        return tuple(left * v for v in right)
    if op in "*/" and isinstance(left, tuple) and isinstance(right, float):
        if op == "/" and right == 0.0:
            raise _fail(expr, "division by zero", "a divisor other than 0")
        return tuple(v * right if op == "*" else v / right for v in left)
    kinds = f"{_kind(left)} {op} {_kind(right)}"
    raise _fail(expr, f"cannot compute {kinds}", "numbers, or vectors with + - and scaling")


def _kind(value: Value) -> str:
    return f"vector of {len(value)}" if isinstance(value, tuple) else "number"


def _fail(expr: Binary, message: str, expected: str) -> SceneError:
    return SceneError(message, location=expr.span.location(), expected=expected)
