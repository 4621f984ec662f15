# Statistics of one task-motion planning run.

float64 total_time                   # wall time from goal to result, s
float64 task_time                    # time in the task planner, s
float64 motion_time                  # time refining operators into motion, s
float64 verify_time                  # time verifying the plan, s
uint32 horizon                       # task horizon (steps) of the returned plan
uint32 task_plans                    # task plans produced by the task planner
uint32 refinements_tried             # operator refinements attempted
uint32 refinements_failed            # operator refinements that failed (each adds a constraint)
uint32 cache_hits                    # refinements reused from the prefix cache
uint32 ground_actions                # reachable ground actions given to the task planner
uint32 ground_fluents                # reachable ground fluents given to the task planner
uint64 peak_memory                   # peak resident memory of the planner process, bytes (0 = unknown)
