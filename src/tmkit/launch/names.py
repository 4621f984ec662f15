"""ROS 2 names: which node names, namespaces and topic/service/action names are valid,
and how relative (``scan``) and private (``~/scan``) names expand to absolute ones.

The rules are those of ``rcl``/``rmw`` name validation: tokens of letters, digits and
underscores that do not start with a digit, separated by single slashes. Each check
returns ``None`` when the name is valid, or a short description of what is wrong.
"""

from __future__ import annotations

import re

_TOKEN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
#: rmw limits fully qualified names to 255 characters (the DDS topic name budget is
#: smaller still; 255 is the bound every name check here applies).
MAX_NAME_LENGTH = 255


def node_name_problem(name: str) -> str | None:
    """Why ``name`` is not a valid node name (a single token), or None."""
    if not name:
        return "a node name must not be empty"
    if len(name) > MAX_NAME_LENGTH:
        return f"a node name must be at most {MAX_NAME_LENGTH} characters"
    if not _TOKEN.fullmatch(name):
        return "a node name is letters, digits and underscores, and must not start with a digit"
    return None


def _tokens_problem(tokens: list[str], what: str) -> str | None:
    for token in tokens:
        if not token:
            return f"{what} must not contain '//' or end with '/'"
        if not _TOKEN.fullmatch(token):
            return (
                f"{what} is made of letters, digits and underscores between slashes, "
                f"and no part may start with a digit (not '{token}')"
            )
    return None


def normalize_namespace(namespace: str) -> str:
    """``""`` and ``"/"`` are the root namespace ``"/"``; ``"robot"`` means ``"/robot"``."""
    if namespace in ("", "/"):
        return "/"
    return namespace if namespace.startswith("/") else "/" + namespace


def namespace_problem(namespace: str) -> str | None:
    """Why a (normalized, absolute) namespace is invalid, or None."""
    if namespace == "/":
        return None
    if len(namespace) > MAX_NAME_LENGTH:
        return f"a namespace must be at most {MAX_NAME_LENGTH} characters"
    return _tokens_problem(namespace[1:].split("/"), "a namespace")


def topic_name_problem(name: str) -> str | None:
    """Why ``name`` is not a valid topic, service or action name, or None.

    Absolute (``/scene/get``), relative (``get``) and private (``~/get``) names are valid.
    """
    if not name:
        return "a name must not be empty"
    if len(name) > MAX_NAME_LENGTH:
        return f"a name must be at most {MAX_NAME_LENGTH} characters"
    if name == "~":
        return None
    body = name[2:] if name.startswith("~/") else name[1:] if name.startswith("/") else name
    if name.startswith("~") and not name.startswith("~/"):
        return "'~' must be followed by '/' (as in '~/name')"
    return _tokens_problem(body.split("/"), "a name")


def resolve_name(name: str, namespace: str, node: str) -> str:
    """The absolute name ``name`` has for node ``node`` in ``namespace``.

    ``/a`` stays; ``a`` becomes ``<namespace>/a``; ``~/a`` becomes
    ``<namespace>/<node>/a`` (``~`` alone is the node's own name).
    """
    base = "" if namespace == "/" else namespace
    if name.startswith("/"):
        return name
    if name == "~":
        return f"{base}/{node}"
    if name.startswith("~/"):
        return f"{base}/{node}/{name[2:]}"
    return f"{base}/{name}"
