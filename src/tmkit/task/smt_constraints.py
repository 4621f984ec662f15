"""Constraints and invariants as SMT-LIB text over an encoding's variables.

Pure text, like the encodings: the session (:mod:`tmkit.task.smt_planner`) decides
where each piece goes (the base level or the goal scope of a horizon).

* :func:`forbid_text`: action ``j`` is not taken at step ``t`` where the partial state
  holds, the state being what the action sees (inside a parallel step, the state after
  the earlier actions of that step); :func:`forbid_template` renders it once for every
  step.
* :func:`state_step_texts`: a state formula holds at the start of step ``t`` and, in
  the parallel encoding, before every action taken inside it.
* :func:`forbid_sequential_plan` and :func:`forbid_sequence_text`: the linearized plan
  is not this sequence of actions (for the parallel encoding, whatever its grouping into
  steps: an automaton over the steps).
* :func:`block_assignment`: not exactly these actions at these steps.
* :func:`invariant_template`: the binary invariants of one state.
"""

from __future__ import annotations

from collections.abc import Sequence

from tmkit.task.constraints import Occurrence
from tmkit.task.ground_constraints import GroundForbid, GroundStateFormula
from tmkit.task.invariants import Invariants
from tmkit.task.smt_encoding import Encoder, T
from tmkit.task.smt_text import View, conj, disj, neg, state_view

#: The placeholder for the state's step in :func:`invariant_template`.
TEMPLATE_STEP = "@t@"


def forbid_text(encoder: Encoder, c: GroundForbid, t: int) -> str:
    return encoder.instantiate(forbid_template(encoder, c), t)


def forbid_template(encoder: Encoder, c: GroundForbid) -> str:
    """:func:`forbid_text` for any step (instantiated by :meth:`Encoder.instantiate`): a
    forbidden operator in a complete state is rendered once, not once a step."""
    view: View = encoder.view_before_template(c.action)
    parts = [encoder.action_name(c.action, T)]
    parts += [encoder.render.formula(lit, view) for lit in c.literals]
    return neg(conj(parts))


def state_text(encoder: Encoder, c: GroundStateFormula, view: View) -> str:
    text = encoder.render.formula(c.formula, view)
    return neg(text) if c.when is Occurrence.NEVER else text


def state_step_texts(encoder: Encoder, c: GroundStateFormula, t: int, parallel: bool) -> list[str]:
    """An "always" or "never" formula for step ``t``: at its first state and, in a
    parallel step, in the state each taken action starts from."""
    texts = [state_text(encoder, c, state_view(str(t)))]
    if parallel:
        for j in range(len(encoder.task.actions)):
            text = state_text(encoder, c, encoder.view_before(j, t))
            if text != "true":
                texts.append(f"(=> {encoder.action_name(j, t)} {text})")
    return texts


def forbid_sequential_plan(encoder: Encoder, plan: Sequence[int], horizon: int) -> str:
    """The sequential encoding ends plans with empty steps only: a plan has one
    representation at a horizon, and one clause excludes it."""
    n = len(plan)
    parts = [encoder.action_name(j, t) for t, j in enumerate(plan)]
    if n < horizon:
        parts.append(f"(not any_{n})")
    return neg(conj(parts))


def forbid_sequence_text(encoder: Encoder, plan: Sequence[int], horizon: int, tag: str) -> str:
    """ "The linearized plan is not ``plan``", whatever the grouping into steps.

    ``{tag}z{t}_{k}``: the actions of the steps before ``t``, in order, are the first
    ``k`` of ``plan``. A step takes a segment of it (actions in the step order, none of
    the plan's others and nothing else) or leaves the automaton with no state at all.
    ``tag`` makes the names unique.
    """
    h, n = horizon, len(plan)
    name = encoder.action_name
    position = encoder.position
    members = sorted(set(plan))
    outside = [j for j in range(len(encoder.task.actions)) if j not in set(plan)]
    lines = []
    for t in range(h + 1):
        lines += [f"(declare-const {tag}z{t}_{k} Bool)" for k in range(n + 1)]
    lines.append(f"(assert {tag}z0_0)")
    lines += [f"(assert (not {tag}z0_{k}))" for k in range(1, n + 1)]
    segments = []  # (k, k2): plan[k:k2] can be one step (strictly in the step order)
    for k in range(n + 1):
        segments.append((k, k))
        for k2 in range(k + 1, n + 1):
            if k2 - k > 1 and position[plan[k2 - 1]] <= position[plan[k2 - 2]]:
                break
            segments.append((k, k2))
    for t in range(h):
        other = disj([name(j, t) for j in outside])
        by_end: dict[int, list[str]] = {}
        for k, k2 in segments:
            taken = set(plan[k:k2])
            parts = [f"{tag}z{t}_{k}", neg(other)]
            parts += [name(j, t) if j in taken else neg(name(j, t)) for j in members]
            by_end.setdefault(k2, []).append(conj(parts))
        for k2 in range(n + 1):
            lines.append(f"(assert (= {tag}z{t + 1}_{k2} {disj(by_end.get(k2, []))}))")
    lines.append(f"(assert (not {tag}z{h}_{n}))")
    return "\n".join(lines)


def block_assignment(encoder: Encoder, groups: Sequence[Sequence[int]]) -> str:
    """A clause that excludes exactly this set of actions at each step."""
    parts: list[str] = []
    for t, group in enumerate(groups):
        chosen = set(group)
        for j in range(len(encoder.task.actions)):
            name = encoder.action_name(j, t)
            parts.append(neg(name) if j in chosen else name)
    return "(or " + " ".join(parts) + ")" if parts else "false"


def invariant_template(encoder: Encoder, invariants: Invariants) -> str:
    """The invariant clauses of one state, the step written as :data:`TEMPLATE_STEP`."""
    code = encoder.render.code
    lines = []
    for l1, l2 in invariants.clauses:
        literals = []
        for literal in (l1, l2):
            fact = invariants.facts[literal // 2]
            if fact[0] == "p":
                text = f"p{fact[1]}_{TEMPLATE_STEP}"
            else:
                text = f"(= f{fact[1]}_{TEMPLATE_STEP} {code(fact[-1])})"
            literals.append(neg(text) if literal % 2 else text)
        lines.append(f"(assert (or {literals[0]} {literals[1]}))")
    return "\n".join(lines)
