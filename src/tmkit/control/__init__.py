"""The control law of execution, as pure functions of state and time (the control node
owns the loop, its process and the clock).

- :mod:`~tmkit.control.joints` — the controlled joints and their limits;
- :mod:`~tmkit.control.trajectory`, :mod:`~tmkit.control.motion`,
  :mod:`~tmkit.control.interpolation` — trajectories checked, timed and evaluated;
- :mod:`~tmkit.control.arm`, :mod:`~tmkit.control.poses`, :mod:`~tmkit.control.qp` —
  end-effector kinematics, pose arithmetic and the Clarabel correction QP;
- :mod:`~tmkit.control.tracker` — one tick of the control law (``step(state, dt)``);
- :mod:`~tmkit.control.segment`, :mod:`~tmkit.control.controller` — what the loop runs
  and the loop's tick (tolerances, faults, stop and hold);
- :mod:`~tmkit.control.plan_input`, :mod:`~tmkit.control.program`,
  :mod:`~tmkit.control.grippers`, :mod:`~tmkit.control.directives`,
  :mod:`~tmkit.control.execution` — plans compiled and executed with their grasps;
- :mod:`~tmkit.control.deadline`, :mod:`~tmkit.control.statistics` — the loop's timing;
- :mod:`~tmkit.control.codes`, :mod:`~tmkit.control.errors` — result codes and errors.
"""
