"""The control law of execution: trajectory interpolation and the QP correction layer, as
pure functions of state and time (the control node owns the loop and the clock)."""
