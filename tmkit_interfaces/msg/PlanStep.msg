# One task action of a task-motion plan with the motion that refines it.

string action                        # the task action as in a plan file, e.g. "PICK-UP block_a front_table 0 -1";
                                     # empty for a step without a task action
PlanSegment[] segments               # executed in order
