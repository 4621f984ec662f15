"""The SMT encodings of a ground task as SMT-LIB 2 text, one step at a time.

Pure text generation (no solver here; :mod:`tmkit.task.smt_planner` feeds the text to
z3). The text of every step is built once as a template and instantiated per step by
renaming, so deepening the horizon costs a string replacement and a parse in z3.

Variables: ``p{i}_{t}`` (Bool) is boolean fluent ``i`` in the state at step ``t``;
``f{i}_{t}`` (a bit-vector) is object fluent ``i``, holding an object's index or
``undefined_code``; ``d{k}_{t}`` is derived atom ``k``; ``a{j}_{t}`` is ground action
``j`` taken at step ``t`` (between states ``t`` and ``t + 1``).

Two encodings:

* ``sequential`` (the original TMKit encoding): at most one action a step, effect axioms
  and explanatory frame axioms, and empty steps only at the end (so each action
  sequence has one representation at a given horizon).
* ``parallel`` (relaxed ∃-step, after Wehrle and Rintanen 2007): the ground actions have
  a fixed order; a step may take any subset of them, executed in that order, and each
  one sees the effects of the earlier ones through *chain* variables
  (``c{i}_{t}_{j}``, ``v{i}_{t}_{j}``: fluent ``i`` after action ``j`` of step ``t``). A
  step is therefore a valid sequential execution by construction, and is linearized
  in the same order. Derived atoms are defined on the step's first state; an action
  that reads one may not follow, in the same step, an action that changed a fluent the
  atom depends on (``m{i}_{t}_{j}`` tracks "changed so far").
"""

from __future__ import annotations

from bisect import bisect_left
from collections.abc import Sequence

from tmkit.task.ground_formulas import derived_refs, state_refs
from tmkit.task.ground_model import (
    GFormula,
    GroundTask,
    ValueExpr,
)
from tmkit.task.smt_text import Names, Renderer, View, action_effects, conj, disj, neg, state_view

T = "@t@"  # the step of a template
N = "@n@"  # the step after it
ENCODINGS = ("sequential", "parallel")


class Encoder:
    """Builds the SMT-LIB text of the initial state, each step, the goal and views."""

    def __init__(self, task: GroundTask, encoding: str, order: Sequence[int] | None = None) -> None:
        if encoding not in ENCODINGS:
            raise ValueError(f"unknown encoding {encoding!r}")
        self.task = task
        self.encoding = encoding
        self.render = Renderer(task)
        self.effects = [action_effects(a) for a in task.actions]
        self.order = list(order) if order is not None else list(range(len(task.actions)))
        self.position = {j: k for k, j in enumerate(self.order)}
        self._writers: dict[tuple[str, int], list[int]] = {}
        for k, j in enumerate(self.order):
            eff = self.effects[j]
            for x in {*eff.adds, *eff.dels}:
                self._writers.setdefault(("p", x), []).append(k)
            for f in eff.assigns:
                self._writers.setdefault(("f", f), []).append(k)
        self.step_template = self._sequential() if encoding == "sequential" else self._parallel()
        self.step_template += "\n" + self._readout()
        self.goal_template = self.render.formula(task.goal, state_view(T))

    # --- declarations ---------------------------------------------------------------
    def _state_declarations(self, step: str) -> list[str]:
        lines = [f"(declare-const p{i}_{step} Bool)" for i in range(len(self.task.atoms))]
        lines += [
            f"(declare-const f{i}_{step} {self.render.sort})" for i in range(len(self.task.fluents))
        ]
        lines += [f"(declare-const d{k}_{step} Bool)" for k in range(len(self.task.derived_atoms))]
        return lines

    def declarations(self, step: int) -> str:
        """Declarations of the state variables of ``step`` (for text that uses them)."""
        return "\n".join(self._state_declarations(str(step)))

    def _derived_definitions(self, step: str) -> list[str]:
        task = self.task
        view = state_view(step)
        lines: list[str] = []
        for component in task.derived_order:
            if len(component) == 1 and component[0] not in derived_refs(
                task.derived_bodies[component[0]]
            ):
                k = component[0]
                lines.append(
                    f"(assert (= d{k}_{step} {self.render.formula(task.derived_bodies[k], view)}))"
                )
                continue
            # a recursive stratum: its least fixpoint by |component| rounds of the rules
            members = set(component)
            previous: dict[int, str] = {k: "false" for k in component}
            for layer in range(len(component)):
                names = {k: f"d{k}_{step}_l{layer}" for k in component}
                last = layer == len(component) - 1
                if last:
                    names = {k: f"d{k}_{step}" for k in component}
                layer_view = View(view.atom, view.fluent, _layer_names(previous, members, step))
                for k in component:
                    if not last:
                        lines.append(f"(declare-const {names[k]} Bool)")
                    body = self.render.formula(task.derived_bodies[k], layer_view)
                    lines.append(f"(assert (= {names[k]} {body}))")
                previous = names
        return lines

    def initial(self) -> str:
        """Declarations and the initial state at step 0."""
        task = self.task
        lines = self._state_declarations("0")
        for i in range(len(task.atoms)):
            variable = f"p{i}_0"
            lines.append(f"(assert {variable if i in task.init_atoms else neg(variable)})")
        for i, value in enumerate(task.init_values):
            lines.append(f"(assert (= f{i}_0 {self.render.code(value)}))")
        lines += self._derived_definitions("0")
        return "\n".join(lines)

    def step(self, t: int) -> str:
        """The transition from state ``t`` to ``t + 1`` (declares state ``t + 1``)."""
        text = self.step_template.replace(T, str(t)).replace(N, str(t + 1))
        if self.encoding == "sequential" and t > 0:
            text += f"\n(assert (=> any_{t} any_{t - 1}))"
        return text

    def goal(self, horizon: int) -> str:
        return f"(assert {self.goal_template.replace(T, str(horizon))})"

    def _readout(self) -> str:
        """``k{t}``: a bit-vector whose bit ``j`` is action ``j`` at step ``t``, so a model
        is read with one evaluation a step."""
        count = len(self.task.actions)
        if count == 0:
            return ""
        bits = [f"(ite a{j}_{T} #b1 #b0)" for j in reversed(range(count))]
        value = bits[0] if count == 1 else "(concat " + " ".join(bits) + ")"
        return f"(declare-const k{T} (_ BitVec {count}))\n(assert (= k{T} {value}))"

    def readout_name(self, t: int) -> str:
        return f"k{t}"

    def action_name(self, j: int, t: int | str) -> str:
        return f"a{j}_{t}"

    # --- views for constraints -----------------------------------------------------------
    def view_before(self, j: int, t: int) -> View:
        """The names of the fluents as action ``j`` of step ``t`` sees them."""
        return self._view_before(j, str(t), str(t + 1))

    def view_before_template(self, j: int) -> View:
        """:meth:`view_before` for any step: the names carry the placeholders that
        :meth:`instantiate` replaces, so a constraint is rendered once for all steps."""
        return self._view_before(j, T, N)

    def instantiate(self, template: str, t: int) -> str:
        """Text rendered with :meth:`view_before_template`, for step ``t``."""
        return template.replace(T, str(t)).replace(N, str(t + 1))

    def _view_before(self, j: int, now: str, after: str) -> View:
        if self.encoding == "sequential":
            return state_view(now)
        position = self.position[j]

        def name(kind: str, i: int) -> str:
            writers = self._writers.get((kind, i), [])
            k = bisect_left(writers, position) - 1
            if k < 0:
                return f"{kind}{i}_{now}"
            writer = writers[k]
            if writer == writers[-1]:
                return f"{kind}{i}_{after}"
            return f"{'c' if kind == 'p' else 'v'}{i}_{now}_{self.order[writer]}"

        return View(lambda i: name("p", i), lambda i: name("f", i), lambda k: f"d{k}_{now}")

    # --- sequential -------------------------------------------------------------------------
    def _sequential(self) -> str:
        task = self.task
        r = self.render
        now, _nxt = state_view(T), state_view(N)
        lines = self._state_declarations(N)
        actions = [f"a{j}_{T}" for j in range(len(task.actions))]
        lines += [f"(declare-const {a} Bool)" for a in actions]
        adders: dict[int, list[str]] = {}
        deleters: dict[int, list[str]] = {}
        assigners: dict[int, list[str]] = {}
        for j, action in enumerate(task.actions):
            a = actions[j]
            pre = r.formula(action.precondition, now)
            if pre != "true":
                lines.append(f"(assert (=> {a} {pre}))")
            eff = self.effects[j]
            for x, cond in eff.adds.items():
                c = r.formula(cond, now)
                lines.append(f"(assert (=> {conj([a, c])} p{x}_{N}))")
                adders.setdefault(x, []).append(conj([a, c]))
            for x, cond in eff.dels.items():
                c = r.formula(cond, now)
                add = r.formula(eff.adds[x], now) if x in eff.adds else "false"
                lines.append(f"(assert (=> {conj([a, c, neg(add)])} (not p{x}_{N})))")
                deleters.setdefault(x, []).append(conj([a, c]))
            for f, pairs in eff.assigns.items():
                for cond, value in pairs:
                    c = r.formula(cond, now)
                    lines.append(f"(assert (=> {conj([a, c])} (= f{f}_{N} {r.value(value, now)})))")
                    assigners.setdefault(f, []).append(conj([a, c]))
                lines += self._conflicts(a, pairs, now)
        for x in range(len(task.atoms)):
            lines.append(f"(assert (=> (and p{x}_{T} (not p{x}_{N})) {disj(deleters.get(x, []))}))")
            lines.append(f"(assert (=> (and (not p{x}_{T}) p{x}_{N}) {disj(adders.get(x, []))}))")
        for f in range(len(task.fluents)):
            lines.append(f"(assert (=> (not (= f{f}_{T} f{f}_{N})) {disj(assigners.get(f, []))}))")
        if len(actions) > 1:
            lines.append(f"(assert ((_ at-most 1) {' '.join(actions)}))")
        lines.append(f"(declare-const any_{T} Bool)")
        lines.append(f"(assert (= any_{T} {disj(actions)}))")
        lines += self._derived_definitions(N)
        return "\n".join(lines)

    def _conflicts(self, a: str, pairs: list[tuple[GFormula, ValueExpr]], view: View) -> list[str]:
        lines = []
        r = self.render
        for k in range(len(pairs)):
            for m in range(k + 1, len(pairs)):
                (c1, v1), (c2, v2) = pairs[k], pairs[m]
                if v1 == v2:
                    continue
                both = conj([a, r.formula(c1, view), r.formula(c2, view)])
                lines.append(f"(assert (=> {both} (= {r.value(v1, view)} {r.value(v2, view)})))")
        return lines

    # --- parallel (relaxed ∃-step with chains) --------------------------------------------------
    def _parallel(self) -> str:
        task = self.task
        r = self.render
        lines = self._state_declarations(N)
        current_atom = [f"p{i}_{T}" for i in range(len(task.atoms))]
        current_fluent = [f"f{i}_{T}" for i in range(len(task.fluents))]
        view = View(lambda i: current_atom[i], lambda i: current_fluent[i], lambda k: f"d{k}_{T}")
        last: dict[tuple[str, int], int] = {key: ks[-1] for key, ks in self._writers.items()}
        deps = self._derived_dependencies()
        readers_need: set[tuple[str, int]] = set()
        reads_derived: dict[int, set[int]] = {}
        for j, action in enumerate(task.actions):
            refs = derived_refs(action.precondition)
            for effect in action.effects:
                refs |= derived_refs(effect.condition)
            if refs:
                reads_derived[j] = refs
                for k in refs:
                    readers_need |= deps[k]
        modified: dict[tuple[str, int], str] = {}
        for k, j in enumerate(self.order):
            action = task.actions[j]
            a = f"a{j}_{T}"
            lines.append(f"(declare-const {a} Bool)")
            pre = r.formula(action.precondition, view)
            if pre != "true":
                lines.append(f"(assert (=> {a} {pre}))")
            for key in sorted({y for d in reads_derived.get(j, ()) for y in deps[d]}):
                if key in modified:
                    lines.append(f"(assert (=> {a} (not {modified[key]})))")
            eff = self.effects[j]
            updates_atom: dict[int, str] = {}
            updates_fluent: dict[int, str] = {}
            for x in sorted({*eff.adds, *eff.dels}):
                add = conj([a, r.formula(eff.adds[x], view)]) if x in eff.adds else "false"
                dele = conj([a, r.formula(eff.dels[x], view)]) if x in eff.dels else "false"
                expr = disj([add, conj([current_atom[x], neg(dele)])])
                name = f"p{x}_{N}" if last[("p", x)] == k else f"c{x}_{T}_{j}"
                if name.startswith("c"):
                    lines.append(f"(declare-const {name} Bool)")
                lines.append(f"(assert (= {name} {expr}))")
                updates_atom[x] = name
            for f in sorted(eff.assigns):
                pairs = eff.assigns[f]
                expr = current_fluent[f]
                for cond, value in reversed(pairs):
                    expr = f"(ite {conj([a, r.formula(cond, view)])} {r.value(value, view)} {expr})"
                name = f"f{f}_{N}" if last[("f", f)] == k else f"v{f}_{T}_{j}"
                if name.startswith("v"):
                    lines.append(f"(declare-const {name} {r.sort})")
                lines.append(f"(assert (= {name} {expr}))")
                lines += self._conflicts(a, pairs, view)
                updates_fluent[f] = name
            for x, name in updates_atom.items():
                current_atom[x] = name
            for f, name in updates_fluent.items():
                current_fluent[f] = name
            for key in [("p", x) for x in updates_atom] + [("f", f) for f in updates_fluent]:
                if key in readers_need:
                    flag = f"m{key[0]}{key[1]}_{T}_{j}"
                    lines.append(f"(declare-const {flag} Bool)")
                    lines.append(f"(assert (= {flag} {disj([modified.get(key, 'false'), a])}))")
                    modified[key] = flag
        lines += self._derived_definitions(N)
        return "\n".join(lines)

    def _derived_dependencies(self) -> list[set[tuple[str, int]]]:
        """For each derived atom, the basic fluents it depends on (through other atoms too)."""
        task = self.task
        deps: list[set[tuple[str, int]]] = [set() for _ in task.derived_atoms]
        for component in task.derived_order:  # dependencies first
            combined: set[tuple[str, int]] = set()
            for k in component:
                body = task.derived_bodies[k]
                combined |= state_refs(body)
                for other in derived_refs(body):
                    if other not in component:
                        combined |= deps[other]
            for k in component:
                deps[k] = set(combined)
        return deps


def _layer_names(previous: dict[int, str], members: set[int], step: str) -> Names:
    """Derived atoms of a recursive stratum by their previous layer, others as usual."""

    def name(k: int) -> str:
        return previous[k] if k in members else f"d{k}_{step}"

    return name
