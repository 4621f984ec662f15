"""The task layer: PDDL, grounding, task planners that yield alternate plans, a validator.

This first part holds the PDDL front end: :mod:`~tmkit.task.domain_parser`,
:mod:`~tmkit.task.problem_parser` and problems from code (:mod:`~tmkit.task.facts`).
"""
