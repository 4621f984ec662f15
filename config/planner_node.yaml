# Parameters of the planner node (tmkit_planner planner_node). Relative paths are
# relative to the node's working directory (the TMKit checkout when started by
# `tmkit launch`).
planner:
  ros__parameters:
    # The registered domains: scene files, PDDL domain, semantics and problems of each.
    # Loaded once when the node starts; a goal only names a domain and a problem.
    domains_file: config/planner_domains.yaml
    # A goal that arrives while another is planned waits for it (true), or ends at once
    # with BUSY (false).
    queue_goals: false
    # Plan from the scene node's current scene (/scene/get_scene) rather than from the
    # domain's own scene files.
    use_scene_node: true
    # How long to wait for the scene node's answer, s.
    scene_timeout: 5.0
    # Feedback messages per second while planning, Hz.
    feedback_rate: 10.0
    # Defaults of every goal (a goal's own values, when set, win; then the domain's).
    task_planner: smt            # smt | fast-downward
    motion_planner: RRTConnect   # an OMPL planner name
    motion_timeout: 3.0          # time of one motion plan, s (grows with the task horizon)
    time_budget: 120.0           # time of a whole run, s (0: unlimited)
    max_steps: 10                # largest task horizon
    seed: 1                      # random seed of the motion planners
    constraint: informed         # informed | plan | collision
