"""Binary invariants of a ground task: clauses ``l1 ∨ l2`` true in every reachable state.

Planning as satisfiability is much faster when the solver is told the task's
invariants ("the hand holds at most one block", "a held block has no position"), which
it would otherwise have to learn. This is the iterative algorithm of Rintanen (2000)
restricted to two-literal clauses: start from every clause true in the initial state,
and drop a clause as long as some action may falsify it given the clauses still kept;
what remains is preserved by every action, hence invariant.

Facts are the boolean fluents (``0 .. len(atoms) - 1``) followed by one fact per value
of each object fluent (``fluent = value``). A literal is ``2 * fact`` (true) or
``2 * fact + 1`` (false). Clause sets are bitsets (Python integers) per literal, so an
action costs a few big-integer operations per literal it falsifies. Only the literal
conjuncts of a precondition are used (sound: knowing less keeps fewer clauses);
conditional effects count as possibly happening when falsifying and never as certain.
"""

from __future__ import annotations

from dataclasses import dataclass

from tmkit.task.ground_model import GAnd, GAtom, GConst, GCopy, GFormula, GNot, GroundTask, GValue


@dataclass(frozen=True)
class Invariants:
    """Kept clauses as literal pairs ``(l1, l2)``, ``l1 < l2``; ``facts[k]`` says what fact
    ``k`` is: ``("p", atom)`` or ``("f", fluent, value)``."""

    clauses: tuple[tuple[int, int], ...]
    facts: tuple[tuple[str, int] | tuple[str, int, int], ...]
    iterations: int


class FactLiterals:
    """The facts of a task (boolean fluents, then one per value of each object fluent)
    and the literals of a precondition over them."""

    def __init__(self, task: GroundTask) -> None:
        self.count = len(task.atoms)
        self.facts: list[tuple[str, int] | tuple[str, int, int]] = [
            ("p", i) for i in range(self.count)
        ]
        self.value: dict[tuple[int, int], int] = {}
        for f, domain in enumerate(task.domains):
            for v in domain:
                self.value[(f, v)] = self.count
                self.facts.append(("f", f, v))
                self.count += 1

    def literals(self, formula: GFormula) -> list[int]:
        parts = formula.args if isinstance(formula, GAnd) else (formula,)
        out: list[int] = []
        for part in parts:
            negated = isinstance(part, GNot)
            inner = part.arg if isinstance(part, GNot) else part
            if isinstance(inner, GAtom):
                out.append(2 * inner.index + negated)
            elif isinstance(inner, GValue) and (inner.fluent, inner.value) in self.value:
                out.append(2 * self.value[(inner.fluent, inner.value)] + negated)
        return out


def _bits(value: int) -> list[int]:
    """The positions of the set bits of ``value``, lowest first."""
    out = []
    while value:
        low = value & -value
        out.append(low.bit_length() - 1)
        value ^= low
    return out


def _related(task: GroundTask, facts: FactLiterals, literal_count: int) -> list[int]:
    """For each fact, the literals of the facts it may form a candidate clause with."""
    objects: list[frozenset[str]] = []
    for fact in facts.facts:
        if fact[0] == "p":
            objects.append(frozenset(task.atoms[fact[1]][1:]))
        else:
            key = task.fluents[fact[1]]
            value = fact[-1]
            objects.append(
                frozenset(key[1:]) | ({task.objects[value]} if value >= 0 else frozenset())
            )
    by_object: dict[str, int] = {}
    by_predicate: dict[str, int] = {}
    anywhere = 0
    for k, names in enumerate(objects):
        bits = 0b11 << (2 * k)
        if not names:
            anywhere |= bits
        for name in names:
            by_object[name] = by_object.get(name, 0) | bits
        if facts.facts[k][0] == "p":  # boolean facts of one predicate: "at most one held"
            predicate = task.atoms[facts.facts[k][1]][0]
            by_predicate[predicate] = by_predicate.get(predicate, 0) | bits
    full = (1 << literal_count) - 1
    related = []
    for k, names in enumerate(objects):
        if not names:
            related.append(full)
            continue
        mask = anywhere
        for name in names:
            mask |= by_object[name]
        if facts.facts[k][0] == "p":
            mask |= by_predicate[task.atoms[facts.facts[k][1]][0]]
        related.append(mask)
    return related


def binary_invariants(task: GroundTask, max_iterations: int = 100) -> Invariants:
    facts = FactLiterals(task)
    literal_count = 2 * facts.count
    full = (1 << literal_count) - 1
    true_init = 0
    for i in range(len(task.atoms)):
        true_init |= 1 << (2 * i if i in task.init_atoms else 2 * i + 1)
    for (f, v), k in facts.value.items():
        true_init |= 1 << (2 * k if task.init_values[f] == v else 2 * k + 1)
    # Candidates: clauses over two facts that share an object, or are boolean facts of
    # one predicate, or where one fact has no arguments. Starting from fewer candidates
    # is sound (what remains is still inductive) and skips the many unrelated pairs that
    # would be dropped anyway.
    related = _related(task, facts, literal_count)
    clauses = [
        (full if (true_init >> lit) & 1 else true_init) & related[lit // 2]
        for lit in range(literal_count)
    ]
    for lit in range(literal_count):
        clauses[lit] &= ~((1 << lit) | (1 << (lit ^ 1)))
    # values of one fluent exclude each other anyway (the encoding says so): drop those pairs
    for f, domain in enumerate(task.domains):
        same = 0
        for v in domain:
            same |= 0b11 << (2 * facts.value[(f, v)])
        for v in domain:
            k = facts.value[(f, v)]
            clauses[2 * k] &= ~same
            clauses[2 * k + 1] &= ~same
    actions = []
    for action in task.actions:
        pre = facts.literals(action.precondition)
        falsified = 0
        certain = 0
        for effect in action.effects:
            sure = isinstance(effect.condition, GConst) and effect.condition.value
            for x in effect.adds:
                falsified |= 1 << (2 * x + 1)
                certain |= (1 << (2 * x)) if sure else 0
            for x in effect.dels:
                falsified |= 1 << (2 * x)
                certain |= (1 << (2 * x + 1)) if sure else 0
            for f, expr in effect.assigns:
                for v in task.domains[f]:
                    k = facts.value[(f, v)]
                    if isinstance(expr, GCopy):  # any value may come: both literals may fall
                        falsified |= 0b11 << (2 * k)
                    elif expr != v:
                        falsified |= 1 << (2 * k)
                        certain |= (1 << (2 * k + 1)) if sure else 0
                    else:
                        falsified |= 1 << (2 * k + 1)
                        certain |= (1 << (2 * k)) if sure else 0
        falsified &= ~certain  # e.g. delete-and-add of one atom: the add wins
        pre_bits = 0
        for p in pre:
            pre_bits |= 1 << p
        actions.append((pre, pre_bits, falsified, certain))
    # Rounds over the actions until nothing changes. An action needs another look only
    # when a clause set it reads (those of its negated precondition literals) lost
    # clauses since its last look: its violations can otherwise only have shrunk.
    lowered = [_bits(falsified) for _, _, falsified, _ in actions]
    changed_at = [0] * literal_count
    last_look = [-1] * len(actions)
    clock = 0
    iterations = 0
    changed = True
    while changed and iterations < max_iterations:
        changed = False
        iterations += 1
        for index, (pre, pre_bits, falsified, certain) in enumerate(actions):
            seen = last_look[index]
            if seen >= 0 and all(changed_at[p ^ 1] <= seen for p in pre):
                continue
            clock += 1
            last_look[index] = clock
            known = certain | pre_bits
            for p in pre:
                known |= clauses[p ^ 1]  # (¬p ∨ m) and p before the action give m
            known &= ~falsified
            for l1 in lowered[index]:
                violated = clauses[l1] & ~known
                if not violated:
                    continue
                changed = True
                clock += 1
                clauses[l1] &= ~violated
                changed_at[l1] = clock
                rest = violated
                while rest:
                    low = rest & -rest
                    l2 = low.bit_length() - 1
                    clauses[l2] &= ~(1 << l1)
                    changed_at[l2] = clock
                    rest ^= low
    kept: list[tuple[int, int]] = []
    for l1 in range(literal_count):
        bits = clauses[l1] >> (l1 + 1)
        while bits:
            low = bits & -bits
            kept.append((l1, l1 + low.bit_length()))
            bits ^= low
    return Invariants(tuple(kept), tuple(facts.facts), iterations)


def fact_literals(task: GroundTask) -> FactLiterals:
    """The fact numbering the invariants use (shared by the action order)."""
    return FactLiterals(task)
