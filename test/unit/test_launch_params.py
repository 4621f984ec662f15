"""Inline parameters: nesting flattens to dotted names, arrays keep one type, and the
``-p name:=value`` text reads back (as YAML, as ROS reads it) to the same typed value."""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml
from hypothesis import given
from hypothesis import strategies as st

from tmkit.launch.errors import LaunchError
from tmkit.launch.params import format_param_value, inline_parameters
from tmkit.launch.yaml_nodes import parse_yaml


def params(text: str) -> dict[str, object]:
    doc = parse_yaml(Path("g.yaml"), text)
    assert doc.root is not None
    return dict(inline_parameters(doc, doc.root))


def test_nested_mappings_become_dotted_names() -> None:
    found = params("a: 1\nb: {c: 2.5, d: {e: x}}\nf.g: true\n")
    assert found == {"a": 1, "b.c": 2.5, "b.d.e": "x", "f.g": True}


def test_arrays_have_one_type_and_integers_widen_to_numbers() -> None:
    assert params("a: [1, 2.5]\n") == {"a": (1.0, 2.5)}
    assert params("a: [1, 2]\n") == {"a": (1, 2)}
    assert params("a: [x, 'y']\n") == {"a": ("x", "y")}
    assert params("a: [1e3]\n") == {"a": (1000.0,)}  # YAML 1.2 / ROS: a number
    with pytest.raises(LaunchError, match="mixes bool, int"):
        params("a: [1, true]\n")
    with pytest.raises(LaunchError, match="must be a string, a number or a boolean"):
        params("a: [[1]]\n")


SCALARS = (
    st.booleans()
    | st.integers(min_value=-(2**63), max_value=2**63 - 1)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(alphabet=st.characters(blacklist_categories=["Cs"], blacklist_characters="\x00"))
)


@given(
    SCALARS
    | st.lists(st.integers(-1000, 1000), min_size=1).map(tuple)
    | st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1).map(tuple)
    | st.lists(st.text(max_size=5), min_size=1).map(tuple)
)
def test_formatted_values_read_back_as_the_same_typed_value(value: object) -> None:
    text = format_param_value(value)  # type: ignore[arg-type]
    read = yaml.safe_load(text)
    if isinstance(value, tuple):
        assert isinstance(read, list)
        read = tuple(read)
    assert type(read) is type(value)
    if isinstance(value, float):
        assert math.isclose(read, value, rel_tol=0, abs_tol=0) or read == value
    else:
        assert read == value


def test_floats_always_read_as_floats_and_strings_stay_strings() -> None:
    assert format_param_value(2.0) == "2.0"
    assert format_param_value(1e20) == "1.0e+20"
    assert format_param_value(5e-324) == "5.0e-324"
    for tricky in ("true", "1", "null", "1.5", "[a]", "a: b", "# x", "'", "~"):
        assert yaml.safe_load(format_param_value(tricky)) == tricky
