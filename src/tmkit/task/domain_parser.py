"""The PDDL domain parser: ``(define (domain NAME) ...)`` into a :class:`~tmkit.task.model.Domain`.

Supported: ``:strips :typing :negative-preconditions :disjunctive-preconditions
:equality :existential-preconditions :universal-preconditions
:quantified-preconditions :conditional-effects :adl :derived-predicates
:object-fluents`` (object-valued functions). Anything else (numeric fluents, durative
actions, preferences, ...) is rejected at the requirement with the list of what is
supported. Sections may come in any order; names are case-insensitive.
"""

from __future__ import annotations

from pathlib import Path

from tmkit.errors import location_in_text, one_of
from tmkit.task.errors import PddlError
from tmkit.task.formula_parser import (
    Vocabulary,
    parse_effect,
    parse_formula,
    parse_params,
    parse_type,
    parse_typed_list,
)
from tmkit.task.model import (
    ROOT_TYPE,
    TRUE,
    Action,
    DerivedRule,
    Domain,
    Function,
    Predicate,
    TypeHierarchy,
    TypeSpec,
)
from tmkit.task.sexpr import Node, SList, Symbol, node_error, read_sexprs, text_of

SUPPORTED_REQUIREMENTS = (
    ":strips",
    ":typing",
    ":negative-preconditions",
    ":disjunctive-preconditions",
    ":equality",
    ":existential-preconditions",
    ":universal-preconditions",
    ":quantified-preconditions",
    ":conditional-effects",
    ":adl",
    ":derived-predicates",
    ":domain-axioms",
    ":object-fluents",
)
DOMAIN_SECTIONS = (
    ":requirements",
    ":types",
    ":constants",
    ":predicates",
    ":functions",
    ":action",
    ":derived",
)
ACTION_KEYS = (":parameters", ":precondition", ":effect")


def read_text(path: str | Path, error: type[PddlError] = PddlError) -> str:
    """The text of an input file, or a clear error naming it."""
    try:
        data = Path(path).read_bytes()
    except OSError as exc:
        raise error(f"{path}: cannot read: {exc.strerror or exc}") from None
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        good = len(data[: exc.start].decode("utf-8"))
        raise error(
            f"byte 0x{data[exc.start]:02x} is not UTF-8 text",
            location=location_in_text(str(path), data.decode("utf-8", errors="replace"), good),
            expected="a UTF-8 text file",
        ) from None


def parse_domain_file(path: str | Path) -> Domain:
    return parse_domain(read_text(path), str(path))


def define_body(
    nodes: list[Node], file: str, kind: str, text: str = ""
) -> tuple[Symbol, list[SList]]:
    """The name and sections of the single ``(define (KIND NAME) SECTION...)`` of a file
    (``text``: the file's text, to point at its end when it holds nothing)."""
    if not nodes:
        raise PddlError(
            "the file holds no PDDL (it is empty or only comments)",
            location=location_in_text(file, text, len(text)),
            expected=f"(define ({kind} NAME) ...)",
        )
    if len(nodes) > 1:
        raise node_error(
            nodes[1],
            "unexpected text after the (define ...) form",
            expected="one (define ...) per file",
        )
    top = nodes[0]
    if not isinstance(top, SList) or top.head_key() != "define" or len(top.items) < 2:
        raise node_error(top, f"expected (define ({kind} NAME) ...)", show=False)
    header = top.items[1]
    if (
        not isinstance(header, SList)
        or len(header.items) != 2
        or header.head_key() != kind
        or not isinstance(header.items[1], Symbol)
    ):
        other = "problem" if kind == "domain" else "domain"
        hint = (
            f" (this looks like a {other} file)"
            if isinstance(header, SList) and header.head_key() == other
            else ""
        )
        raise node_error(header, f"expected ({kind} NAME){hint}", expected=f"({kind} NAME)")
    sections: list[SList] = []
    for item in top.items[2:]:
        if not isinstance(item, SList) or item.head_key() is None:
            raise node_error(item, "expected a section such as (:requirements ...)", show=False)
        sections.append(item)
    return header.items[1], sections


def _symbol(node: Node, what: str) -> Symbol:
    if not isinstance(node, Symbol):
        raise node_error(node, f"expected {what}")
    return node


def check_requirements(section: SList) -> tuple[str, ...]:
    found: list[str] = []
    for item in section.items[1:]:
        if not isinstance(item, Symbol) or item.key not in SUPPORTED_REQUIREMENTS:
            raise node_error(
                item,
                f"unsupported requirement '{text_of(item)}'",
                expected=one_of(SUPPORTED_REQUIREMENTS),
            )
        found.append(item.key)
    return tuple(found)


def parse_domain(text: str, file: str) -> Domain:
    name, sections = define_body(read_sexprs(text, file), file, "domain", text)
    spelling: dict[str, str] = {}
    by_key: dict[str, list[SList]] = {}
    for section in sections:
        key = section.head_key() or ""
        if key not in DOMAIN_SECTIONS:
            raise node_error(
                section.items[0],
                f"unknown domain section '{text_of(section.items[0])}'",
                expected=one_of(DOMAIN_SECTIONS),
            )
        if key not in (":action", ":derived") and key in by_key:
            raise node_error(section.items[0], f"section '{key}' appears twice")
        by_key.setdefault(key, []).append(section)

    requirements = (
        check_requirements(by_key[":requirements"][0]) if ":requirements" in by_key else ()
    )
    types = _types(by_key.get(":types", []), spelling)
    constants: dict[str, TypeSpec] = {}
    for section in by_key.get(":constants", []):
        for symbol, spec in parse_typed_list(
            section.items[1:], types, variables=False, what="constant"
        ):
            if symbol.key in constants:
                raise node_error(symbol, f"constant '{symbol.text}' is declared twice")
            constants[symbol.key] = spec
            spelling.setdefault(symbol.key, symbol.text)
    predicates = _predicates(by_key.get(":predicates", []), types, spelling)
    functions = _functions(by_key.get(":functions", []), types, spelling, predicates)
    derived_sections = by_key.get(":derived", [])
    derived_names = frozenset(_derived_head(s, predicates) for s in derived_sections)
    vocab = Vocabulary(types, predicates, functions, constants, derived_names, "constant")
    rules = tuple(_derived(section, vocab) for section in derived_sections)
    actions: list[Action] = []
    for section in by_key.get(":action", []):
        action = _action(section, vocab, spelling)
        if any(a.name == action.name for a in actions):
            raise node_error(
                section.items[1], f"action '{text_of(section.items[1])}' is defined twice"
            )
        actions.append(action)
    spelling.setdefault(name.key, name.text)
    return Domain(
        name=name.key,
        requirements=requirements,
        types=types,
        constants=constants,
        predicates=predicates,
        functions=functions,
        actions=tuple(actions),
        derived=rules,
        spelling=spelling,
    )


def _types(sections: list[SList], spelling: dict[str, str]) -> TypeHierarchy:
    parents: dict[str, str] = {}
    nodes: dict[str, Symbol] = {}
    for section in sections:
        items = section.items[1:]
        pending: list[Symbol] = []
        index = 0
        while index < len(items):
            item = items[index]
            if isinstance(item, Symbol) and item.text == "-":
                if index + 1 >= len(items) or not isinstance(items[index + 1], Symbol):
                    raise node_error(
                        items[index + 1] if index + 1 < len(items) else item,
                        "expected a parent type name after '-'",
                        expected="NAME... - PARENT ((either ...) is not allowed here)",
                    )
                parent = _symbol(items[index + 1], "a parent type name")
                for child in pending:
                    parents[child.key] = parent.key
                if parent.key != ROOT_TYPE and parent.key not in parents:
                    parents[parent.key] = ROOT_TYPE
                nodes.setdefault(parent.key, parent)
                spelling.setdefault(parent.key, parent.text)
                pending = []
                index += 2
                continue
            if not isinstance(item, Symbol) or item.text.startswith("?"):
                raise node_error(item, "expected a type name", expected="NAME... [- PARENT]")
            if item.key == ROOT_TYPE:
                index += 1
                continue
            if item.key in nodes and item.key in parents and parents[item.key] != ROOT_TYPE:
                raise node_error(item, f"type '{item.text}' is declared twice")
            nodes[item.key] = item
            spelling.setdefault(item.key, item.text)
            pending.append(item)
            index += 1
        for child in pending:
            parents.setdefault(child.key, ROOT_TYPE)
    hierarchy = TypeHierarchy(parents)
    for name, node in nodes.items():
        seen = {name}
        current = name
        while current in parents:
            current = parents[current]
            if current in seen:
                raise node_error(
                    node, f"type '{node.text}' is its own ancestor (a cycle in :types)"
                )
            seen.add(current)
    return hierarchy


def _predicates(
    sections: list[SList], types: TypeHierarchy, spelling: dict[str, str]
) -> dict[str, Predicate]:
    predicates: dict[str, Predicate] = {}
    for section in sections:
        for item in section.items[1:]:
            if not isinstance(item, SList) or item.head_key() is None or item.head_key() == "-":
                raise node_error(
                    item, "expected a predicate declaration", expected="(NAME ?x - TYPE ...)"
                )
            head = _symbol(item.items[0], "a predicate name")
            if head.key in predicates:
                raise node_error(head, f"predicate '{head.text}' is declared twice")
            params, _ = parse_params(
                SList(item.items[1:], item.source, item.offset, item.end), types
            )
            predicates[head.key] = Predicate(head.key, params)
            spelling.setdefault(head.key, head.text)
    return predicates


def _functions(
    sections: list[SList],
    types: TypeHierarchy,
    spelling: dict[str, str],
    predicates: dict[str, Predicate],
) -> dict[str, Function]:
    functions: dict[str, Function] = {}
    for section in sections:
        items = section.items[1:]
        pending: list[SList] = []
        index = 0
        while index < len(items):
            item = items[index]
            if isinstance(item, Symbol) and item.text == "-":
                if index + 1 >= len(items) or not pending:
                    raise node_error(item, "expected (NAME ARGS...) - TYPE")
                value_node = items[index + 1]
                if isinstance(value_node, Symbol) and value_node.key == "number":
                    raise node_error(
                        value_node,
                        "numeric functions are not supported",
                        expected="an object type (:object-fluents)",
                    )
                value_types = parse_type(value_node, types)
                for decl in pending:
                    _add_function(decl, value_types, types, functions, predicates, spelling)
                pending = []
                index += 2
                continue
            if not isinstance(item, SList) or item.head_key() is None:
                raise node_error(
                    item,
                    "expected a function declaration",
                    expected="(NAME ?x - TYPE ...) - VALUE_TYPE",
                )
            pending.append(item)
            index += 1
        if pending:
            raise node_error(
                pending[-1],
                "function without a value type (numeric functions are not supported)",
                expected="(NAME ?x - TYPE ...) - VALUE_TYPE",
            )
    return functions


def _add_function(
    decl: SList,
    value_types: TypeSpec,
    types: TypeHierarchy,
    functions: dict[str, Function],
    predicates: dict[str, Predicate],
    spelling: dict[str, str],
) -> None:
    head = _symbol(decl.items[0], "a function name")
    if head.key in functions or head.key in predicates:
        raise node_error(head, f"'{head.text}' is already declared")
    params, _ = parse_params(SList(decl.items[1:], decl.source, decl.offset, decl.end), types)
    functions[head.key] = Function(head.key, params, value_types)
    spelling.setdefault(head.key, head.text)


def _derived_head(section: SList, predicates: dict[str, Predicate]) -> str:
    if (
        len(section.items) != 3
        or not isinstance(section.items[1], SList)
        or section.items[1].head_key() is None
    ):
        raise node_error(
            section,
            "malformed derived predicate",
            show=False,
            expected="(:derived (NAME ?x - TYPE ...) FORMULA)",
        )
    head = _symbol(section.items[1].items[0], "a predicate name")
    if head.key not in predicates:
        raise node_error(
            head,
            f"derived predicate '{head.text}' is not declared in :predicates",
            expected=one_of(predicates),
        )
    return head.key


def _derived(section: SList, vocab: Vocabulary) -> DerivedRule:
    head = section.items[1]
    if not isinstance(head, SList):
        raise node_error(head, "expected (NAME ?x - TYPE ...)")
    name = head.head_key() or ""
    params, scope = parse_params(
        SList(head.items[1:], head.source, head.offset, head.end), vocab.types
    )
    declared = vocab.predicates[name]
    if len(params) != len(declared.params):
        raise node_error(
            head,
            f"derived predicate '{name}' takes {len(declared.params)} "
            f"arguments, the rule has {len(params)}",
        )
    body = parse_formula(section.items[2], scope, vocab)
    return DerivedRule(name, params, body)


def _action(section: SList, vocab: Vocabulary, spelling: dict[str, str]) -> Action:
    if len(section.items) < 2 or not isinstance(section.items[1], Symbol):
        raise node_error(
            section, "an action needs a name", show=False, expected="(:action NAME ...)"
        )
    name = section.items[1]
    spelling.setdefault(name.key, name.text)
    values: dict[str, Node] = {}
    items = section.items[2:]
    if len(items) % 2:
        raise node_error(items[-1], "a keyword without a value", expected=one_of(ACTION_KEYS))
    for key_node, value in zip(items[::2], items[1::2], strict=True):
        if not isinstance(key_node, Symbol) or key_node.key not in ACTION_KEYS:
            raise node_error(
                key_node,
                f"unknown action keyword '{text_of(key_node)}'",
                expected=one_of(ACTION_KEYS),
            )
        if key_node.key in values:
            raise node_error(key_node, f"'{key_node.key}' given twice")
        values[key_node.key] = value
    params_node = values.get(":parameters")
    params, scope = parse_params(params_node, vocab.types) if params_node is not None else ((), {})
    pre_node = values.get(":precondition")
    precondition = parse_formula(pre_node, scope, vocab) if pre_node is not None else TRUE
    effect_node = values.get(":effect")
    effects = parse_effect(effect_node, scope, vocab) if effect_node is not None else ()
    return Action(name.key, params, precondition, effects)


__all__ = ["SUPPORTED_REQUIREMENTS", "parse_domain", "parse_domain_file", "read_text"]
