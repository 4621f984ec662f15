"""Loading a semantics file: our API, or an original TMKit script run unchanged.

:func:`load_semantics` reads a Python file and runs it in a namespace of its own:

* ``import tmsmtpy`` and ``import aminopy`` resolve, for this file only, to a fresh pair
  of compatibility modules (:mod:`tmkit.semantics.legacy`); ``sys.modules`` is not
  touched, so other code (and other semantics files) never see them;
* a file that imports either is an original script: it runs with Python 2's eager
  ``map``, ``filter``, ``zip`` and ``range`` (so ``map(f, xs)`` called for its side effects
  does its work), and ``xrange``, ``reduce``, ``basestring``, ``unicode`` and ``long``;
* a file written against :mod:`tmkit.semantics` defines one :class:`~tmkit.semantics.Semantics`
  object at top level.

Semantics are code: the planner loads them only from paths given when it starts (its
parameters, the command line), never from a goal or a topic. Errors (a missing file, a
syntax error, an exception while the file runs, nothing registered) are a
:class:`~tmkit.semantics.errors.SemanticsError` naming the file, line and column.
"""

from __future__ import annotations

import ast
import builtins
import functools
import os
from collections.abc import Callable, Iterable, Mapping
from pathlib import Path
from typing import Any

from tmkit.errors import SourceLocation, TmkitError
from tmkit.semantics.calls import location_in_file
from tmkit.semantics.errors import SemanticsError
from tmkit.semantics.legacy import LegacyRuntime
from tmkit.semantics.registry import DomainSemantics, Semantics

LEGACY_MODULES = ("tmsmtpy", "aminopy")


def _eager(function: Callable[..., Iterable[Any]]) -> Callable[..., list[Any]]:
    @functools.wraps(function)
    def eager(*args: Any, **kwargs: Any) -> list[Any]:
        return list(function(*args, **kwargs))

    return eager


def _python2_map(function: Callable[..., Any] | None, *iterables: Iterable[Any]) -> list[Any]:
    if function is None:  # Python 2: map(None, a, b) zips
        return list(zip(*iterables, strict=False)) if len(iterables) > 1 else list(iterables[0])
    return list(map(function, *iterables))


def _python2_builtins() -> dict[str, Any]:
    return {
        "map": _python2_map,
        "filter": _eager(filter),
        "zip": _eager(zip),
        "range": _eager(range),
        "xrange": range,
        "reduce": functools.reduce,
        "basestring": str,
        "unicode": str,
        "long": int,
    }


def read_source(path: Path) -> str:
    try:
        data = path.read_bytes()
    except OSError as error:
        raise SemanticsError(
            f"cannot read semantics file {path}: {error.strerror or error}",
            expected="a readable Python file",
        ) from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as error:
        line = data[: error.start].count(b"\n") + 1
        raise SemanticsError(
            f"{path}:{line}: the semantics file is not UTF-8 text", expected="a Python file"
        ) from None


def parse_source(text: str, origin: str) -> ast.Module:
    try:
        return ast.parse(text, filename=origin)
    except SyntaxError as error:
        hint = ""
        line_text = (error.text or "").rstrip("\n")
        if line_text.lstrip().startswith(("print ", "exec ")) or "Missing parentheses" in str(
            error.msg
        ):
            hint = " (Python 2 statements such as print without parentheses are not supported)"
        location = SourceLocation(origin, error.lineno or 1, error.offset or 1, line_text or None)
        raise SemanticsError(
            f"syntax error in semantics file: {error.msg}{hint}", location=location
        ) from None


def imports_legacy(tree: ast.Module) -> bool:
    """Whether the file imports ``tmsmtpy`` or ``aminopy`` anywhere."""
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            if any(alias.name.split(".")[0] in LEGACY_MODULES for alias in node.names):
                return True
        elif isinstance(node, ast.ImportFrom) and (node.module or "").split(".")[0] in (
            LEGACY_MODULES
        ):
            return True
    return False


def _importer(modules: Mapping[str, Any]) -> Callable[..., Any]:
    real_import = builtins.__import__

    def importer(
        name: str,
        globals: Mapping[str, Any] | None = None,
        locals: Mapping[str, Any] | None = None,
        fromlist: tuple[str, ...] | list[str] | None = (),
        level: int = 0,
    ) -> Any:
        if level == 0 and name in modules:
            return modules[name]
        return real_import(name, globals, locals, fromlist or (), level)

    return importer


def load_semantics(path: str | os.PathLike[str]) -> DomainSemantics:
    """The semantics defined by the Python file at ``path`` (see the module docstring)."""
    file = Path(path)
    origin = str(file)
    text = read_source(file)
    tree = parse_source(text, origin)
    legacy = imports_legacy(tree)
    runtime = LegacyRuntime(origin)
    namespace_builtins = dict(vars(builtins))
    namespace_builtins["__import__"] = _importer(
        {"tmsmtpy": runtime.tmsmtpy, "aminopy": runtime.aminopy}
    )
    if legacy:
        namespace_builtins.update(_python2_builtins())
    namespace: dict[str, Any] = {
        "__name__": f"tmkit_semantics.{file.stem}",
        "__file__": str(file.resolve()),
        "__builtins__": namespace_builtins,
    }
    try:
        code = compile(tree, str(file.resolve()), "exec")
        exec(code, namespace)  # noqa: S102 (semantics are code, from configured paths only)
    except SemanticsError:
        raise
    except TmkitError as error:
        raise SemanticsError(
            f"while running the semantics file: {error.message}",
            location=location_in_file(error, origin),
            expected=error.expected,
        ) from None
    except Exception as error:
        raise SemanticsError(
            f"while running the semantics file: {type(error).__name__}: {error}",
            location=location_in_file(error, origin),
        ) from None
    return _collect(namespace, runtime, origin)


def _collect(namespace: dict[str, Any], runtime: LegacyRuntime, origin: str) -> DomainSemantics:
    ours = [value for value in namespace.values() if isinstance(value, Semantics)]
    legacy = runtime.semantics()
    if len(ours) > 1:
        raise SemanticsError(
            f"{origin}: the file defines {len(ours)} Semantics objects",
            expected="exactly one Semantics object at top level",
        )
    if ours and legacy is not None:
        raise SemanticsError(
            f"{origin}: the file registers both through tmsmtpy and a Semantics object",
            expected="one of the two",
        )
    if ours:
        return ours[0].freeze(origin)
    if legacy is not None:
        return legacy
    raise SemanticsError(
        f"{origin}: the file defines no semantics",
        expected="a top-level Semantics object, or tm.bind_* calls of a tmsmtpy script",
    )
