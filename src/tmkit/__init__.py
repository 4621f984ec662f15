"""tmkit: task-motion planning and execution, after the Task-Motion Kit (TMKit).

The core library: scene language and graph, PDDL and task planning, motion
planning, domain semantics, plan files and the control law. It imports no ROS;
the ROS 2 nodes in the ``tmkit_*`` packages wrap it.
"""

__version__ = "0.1.0"
