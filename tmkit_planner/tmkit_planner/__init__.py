"""The planner node: serves the task-motion plan action for registered domains."""
