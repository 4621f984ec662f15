"""The control node: a 1 kHz trajectory-tracking loop with a QP correction layer, serving
plan execution and FollowJointTrajectory.
"""
