# A task-motion plan: a start configuration and ordered steps (the content of a .tmp plan file).

std_msgs/Header header               # stamp: when the plan was made; frame_id: the global root frame
string[] variables                   # all configuration variables of the start configuration
float64[] start                      # start value of each variable, rad or m
PlanStep[] steps                     # task actions in order, each with its motions and reparents
string domain                        # the registered domain the plan was made for (may be empty)
uint64 scene_revision                # scene revision the plan starts from (0 = unknown)
