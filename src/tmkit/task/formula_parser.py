"""Typed lists, terms, formulas and effects from s-expressions, checked against a vocabulary.

Shared by the domain parser, the problem parser and facts from code. Every check names
the offending node: an undeclared predicate, function, type, object or variable, a wrong
number of arguments, an argument of the wrong type, or a construct where another was
expected.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from tmkit.errors import one_of
from tmkit.task.model import (
    FALSE,
    ROOT_TYPE,
    TRUE,
    Add,
    And,
    Assign,
    Atom,
    Delete,
    Effect,
    Eq,
    Exists,
    Forall,
    ForallEffect,
    Formula,
    FTerm,
    Function,
    Imply,
    Not,
    Obj,
    Or,
    Param,
    Predicate,
    Term,
    TypeHierarchy,
    TypeSpec,
    Var,
    When,
)
from tmkit.task.sexpr import Node, SList, Symbol, node_error, render, text_of

Scope = Mapping[str, TypeSpec]

FORMULA_SYNTAX = (
    "a formula: (PREDICATE ARG...), (= TERM TERM), (not F), (and F...), (or F...), "
    "(imply F G), (exists (?x - TYPE) F) or (forall (?x - TYPE) F)"
)
EFFECT_SYNTAX = (
    "an effect: (PREDICATE ARG...), (not (PREDICATE ARG...)), (assign (FUNCTION ARG...) VALUE), "
    "(and E...), (when F E) or (forall (?x - TYPE) E)"
)
TERM_SYNTAX = "a variable (?x), an object name, or a function term (FUNCTION ARG...)"


@dataclass(frozen=True)
class Vocabulary:
    """What names a formula may use: declared types, predicates, functions and objects."""

    types: TypeHierarchy
    predicates: Mapping[str, Predicate]
    functions: Mapping[str, Function]
    objects: Mapping[str, TypeSpec]
    derived: frozenset[str] = frozenset()
    object_word: str = "object"


def parse_type(node: Node, types: TypeHierarchy) -> TypeSpec:
    """``block`` or ``(either block location)``."""
    if isinstance(node, Symbol):
        return (_declared_type(node, types),)
    if node.head_key() == "either" and len(node.items) >= 2:
        names: list[str] = []
        for item in node.items[1:]:
            if not isinstance(item, Symbol):
                raise node_error(item, "expected a type name inside (either ...)")
            names.append(_declared_type(item, types))
        return tuple(dict.fromkeys(names))
    raise node_error(node, "expected a type", expected="a type name or (either TYPE TYPE...)")


def _declared_type(symbol: Symbol, types: TypeHierarchy) -> str:
    names = types.names()
    if symbol.key not in names:
        raise node_error(symbol, f"undeclared type '{symbol.text}'", expected=one_of(names))
    return symbol.key


def parse_typed_list(
    items: Sequence[Node], types: TypeHierarchy | None, *, variables: bool, what: str
) -> list[tuple[Symbol, TypeSpec]]:
    """``a b - t c`` as ``[(a, (t,)), (b, (t,)), (c, (object,))]``.

    ``variables`` requires every name to start with ``?`` (and forbids it otherwise).
    ``types`` ``None`` means untyped input is required (no ``-`` at all).
    """
    result: list[tuple[Symbol, TypeSpec]] = []
    pending: list[Symbol] = []
    index = 0
    while index < len(items):
        item = items[index]
        if isinstance(item, Symbol) and item.text == "-":
            if not pending:
                raise node_error(item, f"'-' with no {what} before it", expected=f"{what} - TYPE")
            if index + 1 >= len(items):
                raise node_error(item, "'-' with no type after it", expected=f"{what} - TYPE")
            if types is None:
                raise node_error(item, "types are not declared here", expected=f"untyped {what}s")
            spec = parse_type(items[index + 1], types)
            result.extend((name, spec) for name in pending)
            pending = []
            index += 2
            continue
        if not isinstance(item, Symbol):
            raise node_error(item, f"expected {what}", expected=f"a list of {what}s [- TYPE]")
        is_variable = item.text.startswith("?")
        if variables and (not is_variable or len(item.text) == 1):
            raise node_error(item, f"expected a variable, got '{item.text}'", expected="?name")
        if not variables and is_variable:
            raise node_error(item, f"expected a name, got the variable '{item.text}'")
        pending.append(item)
        index += 1
    result.extend((name, (ROOT_TYPE,)) for name in pending)
    return result


def parse_params(
    node: Node, types: TypeHierarchy, scope: Scope | None = None
) -> tuple[tuple[Param, ...], dict[str, TypeSpec]]:
    """A parameter list ``(?x - t ...)``: the parameters and the scope extended by them."""
    if not isinstance(node, SList):
        raise node_error(
            node, "expected a parenthesized list of variables", expected="(?x - TYPE ...)"
        )
    pairs = parse_typed_list(node.items, types, variables=True, what="variable")
    params: list[Param] = []
    seen: set[str] = set()
    for symbol, spec in pairs:
        if symbol.key in seen:
            raise node_error(symbol, f"variable '{symbol.text}' is declared twice in this list")
        seen.add(symbol.key)
        params.append(Param(symbol.key, spec))
    extended = dict(scope or {})
    extended.update((p.name, p.types) for p in params)
    return tuple(params), extended


def parse_term(node: Node, scope: Scope, vocab: Vocabulary) -> Term:
    if isinstance(node, Symbol):
        if node.text.startswith("?"):
            if node.key not in scope:
                raise node_error(
                    node,
                    f"unbound variable '{node.text}'",
                    expected=one_of(scope)
                    if scope
                    else "a variable bound by a parameter list or quantifier",
                )
            return Var(node.key)
        if node.key not in vocab.objects:
            raise node_error(
                node,
                f"undeclared {vocab.object_word} '{node.text}'",
                expected=one_of(vocab.objects),
            )
        return Obj(node.key)
    head = node.head_key()
    if head is None:
        raise node_error(node, "expected a term", expected=TERM_SYNTAX)
    function = vocab.functions.get(head)
    if function is None:
        raise node_error(
            node.items[0],
            f"undeclared function '{text_of(node.items[0])}'",
            expected=one_of(vocab.functions) if vocab.functions else TERM_SYNTAX,
        )
    args = _arguments(node, function.params, scope, vocab, f"function '{function.name}'")
    return FTerm(function.name, args)


def _arguments(
    node: SList, params: Sequence[Param], scope: Scope, vocab: Vocabulary, what: str
) -> tuple[Term, ...]:
    given = node.items[1:]
    if len(given) != len(params):
        raise node_error(
            node,
            f"wrong number of arguments: {what} takes {len(params)}, got {len(given)}",
            expected=f"({text_of(node.items[0])} {' '.join(p.name for p in params)})",
        )
    args = tuple(parse_term(item, scope, vocab) for item in given)
    for item, arg, param in zip(given, args, params, strict=True):
        _check_type(item, arg, param.types, scope, vocab, what)
    return args


def term_types(term: Term, scope: Scope, vocab: Vocabulary) -> TypeSpec:
    if isinstance(term, Var):
        return scope[term.name]
    if isinstance(term, Obj):
        return vocab.objects[term.name]
    return vocab.functions[term.function].value_types


def _check_type(
    node: Node, term: Term, wanted: TypeSpec, scope: Scope, vocab: Vocabulary, what: str
) -> None:
    have = term_types(term, scope, vocab)
    hierarchy = vocab.types
    if isinstance(term, Obj):
        ok = hierarchy.matches(have, wanted)
    else:  # a variable or a function's value may range over a wider or narrower type
        ok = any(
            hierarchy.is_subtype(h, w) or hierarchy.is_subtype(w, h) for h in have for w in wanted
        )
    if not ok:
        raise node_error(
            node,
            f"type mismatch: {render(node)} is {_spec(have)} but {what} expects "
            f"{_spec(wanted)} here",
            expected=f"an argument of type {_spec(wanted)}",
        )


def _spec(types: TypeSpec) -> str:
    return types[0] if len(types) == 1 else f"(either {' '.join(types)})"


def parse_formula(node: Node, scope: Scope, vocab: Vocabulary) -> Formula:
    if isinstance(node, Symbol):
        raise node_error(node, f"expected a formula, got '{node.text}'", expected=FORMULA_SYNTAX)
    if not node.items:
        return TRUE  # "()" is the empty precondition
    head = node.head_key()
    if head is None:
        raise node_error(node, "expected a formula", expected=FORMULA_SYNTAX)
    rest = node.items[1:]
    if head == "and":
        return And(tuple(parse_formula(item, scope, vocab) for item in rest)) if rest else TRUE
    if head == "or":
        return Or(tuple(parse_formula(item, scope, vocab) for item in rest)) if rest else FALSE
    if head == "not":
        _count(node, 1, "(not F)")
        return Not(parse_formula(rest[0], scope, vocab))
    if head == "imply":
        _count(node, 2, "(imply F G)")
        return Imply(parse_formula(rest[0], scope, vocab), parse_formula(rest[1], scope, vocab))
    if head in ("exists", "forall"):
        _count(node, 2, f"({head} (?x - TYPE) F)")
        params, inner = parse_params(rest[0], vocab.types, scope)
        body = parse_formula(rest[1], inner, vocab)
        return Exists(params, body) if head == "exists" else Forall(params, body)
    if head == "=":
        _count(node, 2, "(= TERM TERM)")
        return Eq(parse_term(rest[0], scope, vocab), parse_term(rest[1], scope, vocab))
    return parse_atom(node, scope, vocab)


def parse_atom(node: SList, scope: Scope, vocab: Vocabulary) -> Atom:
    head = node.head_key()
    predicate = vocab.predicates.get(head or "")
    if predicate is None:
        raise node_error(
            node.items[0] if node.items else node,
            f"undeclared predicate '{text_of(node.items[0]) if node.items else '()'}'",
            expected=one_of(vocab.predicates),
        )
    args = _arguments(node, predicate.params, scope, vocab, f"predicate '{predicate.name}'")
    return Atom(predicate.name, args)


def _count(node: SList, count: int, syntax: str) -> None:
    if len(node.items) - 1 != count:
        raise node_error(
            node,
            f"'{text_of(node.items[0])}' takes {count} argument{'s' if count > 1 else ''}, "
            f"got {len(node.items) - 1}",
            expected=syntax,
        )


def parse_effect(node: Node, scope: Scope, vocab: Vocabulary) -> tuple[Effect, ...]:
    """An effect, flattened into the conjunction of its parts."""
    if isinstance(node, Symbol):
        raise node_error(node, f"expected an effect, got '{node.text}'", expected=EFFECT_SYNTAX)
    if not node.items:
        return ()
    head = node.head_key()
    rest = node.items[1:]
    if head == "and":
        return tuple(e for item in rest for e in parse_effect(item, scope, vocab))
    if head == "not":
        _count(node, 1, "(not (PREDICATE ARG...))")
        inner = rest[0]
        if not isinstance(inner, SList) or inner.head_key() in (None, "and", "or", "not", "="):
            raise node_error(
                inner, "only an atom can be negated in an effect", expected="(PREDICATE ARG...)"
            )
        return (Delete(_effect_atom(inner, scope, vocab)),)
    if head == "when":
        _count(node, 2, "(when CONDITION EFFECT)")
        return (When(parse_formula(rest[0], scope, vocab), parse_effect(rest[1], scope, vocab)),)
    if head == "forall":
        _count(node, 2, "(forall (?x - TYPE) EFFECT)")
        params, inner_scope = parse_params(rest[0], vocab.types, scope)
        return (ForallEffect(params, parse_effect(rest[1], inner_scope, vocab)),)
    if head == "assign":
        return (_assign(node, scope, vocab),)
    if head in ("increase", "decrease", "scale-up", "scale-down"):
        raise node_error(
            node.items[0],
            f"unsupported effect '{head}': numeric fluents are not supported",
            expected="(assign (FUNCTION ARG...) OBJECT) for object-valued functions",
        )
    if head is None:
        raise node_error(node, "expected an effect", expected=EFFECT_SYNTAX)
    if head in ("or", "exists", "imply", "="):
        raise node_error(node.items[0], f"'{head}' is not an effect", expected=EFFECT_SYNTAX)
    return (Add(_effect_atom(node, scope, vocab)),)


def _effect_atom(node: SList, scope: Scope, vocab: Vocabulary) -> Atom:
    atom = parse_atom(node, scope, vocab)
    if atom.predicate in vocab.derived:
        raise node_error(
            node,
            f"derived predicate '{text_of(node.items[0])}' cannot be changed by an effect",
            expected="an effect on a basic (non-derived) predicate",
        )
    for item, arg in zip(node.items[1:], atom.args, strict=True):
        if isinstance(arg, FTerm):
            raise node_error(
                item,
                "a function term cannot be an argument of an effect atom",
                expected="a variable or an object",
            )
    return atom


def _assign(node: SList, scope: Scope, vocab: Vocabulary) -> Assign:
    _count(node, 2, "(assign (FUNCTION ARG...) VALUE)")
    target_node, value_node = node.items[1], node.items[2]
    target = parse_term(target_node, scope, vocab)
    if not isinstance(target, FTerm):
        raise node_error(
            target_node,
            "assign needs a function term to change",
            expected="(assign (FUNCTION ARG...) VALUE)",
        )
    if isinstance(value_node, Symbol) and value_node.key == "undefined":
        return Assign(target, None)
    value = parse_term(value_node, scope, vocab)
    function = vocab.functions[target.function]
    _check_type(
        value_node, value, function.value_types, scope, vocab, f"function '{function.name}'"
    )
    return Assign(target, value)
