"""ROS names: validity as rcl checks it, and expansion of relative and private names."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from tmkit.launch.names import (
    namespace_problem,
    node_name_problem,
    normalize_namespace,
    resolve_name,
    topic_name_problem,
)

TOKEN = st.from_regex(r"[A-Za-z_][A-Za-z0-9_]{0,8}", fullmatch=True)


def test_node_names_are_single_tokens() -> None:
    assert node_name_problem("scene") is None
    assert node_name_problem("_hidden2") is None
    for bad in ("", "2d", "a-b", "a/b", "a b", "x" * 256):
        assert node_name_problem(bad) is not None


def test_namespaces_are_absolute_token_paths() -> None:
    assert normalize_namespace("") == "/" and normalize_namespace("/") == "/"
    assert normalize_namespace("robot/left") == "/robot/left"
    assert namespace_problem("/robot/left") is None
    for bad in ("/robot/", "//a", "/a//b", "/1a", "/a-b"):
        assert namespace_problem(bad) is not None


def test_topic_names_allow_absolute_relative_and_private_forms() -> None:
    for good in ("/tf", "tf", "~/get", "~", "a/b_c/d"):
        assert topic_name_problem(good) is None, good
    for bad in ("", "~get", "/a/", "a//b", "a b", "/2x", "a.b"):
        assert topic_name_problem(bad) is not None, bad


@given(st.lists(TOKEN, min_size=0, max_size=3), TOKEN, st.lists(TOKEN, min_size=1, max_size=3))
def test_resolved_names_are_absolute_and_valid(ns: list[str], node: str, parts: list[str]) -> None:
    namespace = "/" + "/".join(ns) if ns else "/"
    relative = "/".join(parts)
    for name in (relative, "~/" + relative, "/" + relative, "~"):
        resolved = resolve_name(name, namespace, node)
        assert resolved.startswith("/") and "//" not in resolved
        assert topic_name_problem(resolved) is None
    assert resolve_name(relative, namespace, node) == (namespace.rstrip("/") + "/" + relative)
    assert resolve_name("~/" + relative, namespace, node).endswith(f"/{node}/{relative}")
    assert resolve_name("/" + relative, namespace, node) == "/" + relative
