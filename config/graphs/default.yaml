# The default TMKit node graph: `tmkit launch` (no FILE) starts it, and so does
#   ros2 launch launch/graph.launch.py            (on a full ROS 2 install)
# Every key is described in src/tmkit/launch/graph_file.py. Paths are relative to this
# file. The nodes: recorder, scene, sim (the MuJoCo Baxter), control (1 kHz), planner.
shutdown:
  sigint_timeout: 5.0    # s after SIGINT before SIGTERM
  sigterm_timeout: 5.0   # s after SIGTERM before SIGKILL
nodes:
  # Every topic of the graph into one MCAP file (out/recording.mcap, relative to the
  # directory tmkit launch runs in; never overwritten). Starts first, so it hears
  # everything the other nodes publish from their first message on.
  - name: recorder
    package: tmkit_bag
    executable: recorder
    param_files: [../recorder.yaml]
    ready:
      node: true
      timeout: 30.0
    # A killed recorder leaves its file readable up to its last chunk; the restarted
    # one continues in a new file (run_1.mcap, ...). Not required: a recorder that
    # cannot write (a full disk) ends with its error, and the robot is not stopped.
    restart: {policy: on-failure, max_restarts: 3, backoff: 1.0, backoff_max: 10.0}
    required: false

  # The scene: loads the scene files, publishes /robot_description, /tf_static, /tf,
  # the scene graph and its markers, and serves reparents (grasps and releases).
  - name: scene
    package: tmkit_scene
    executable: scene_node
    param_files: [../scene_node.yaml]
    # A restarted scene node takes up the revision and grasps where the killed one left
    # them (kept in this file, relative to the directory tmkit launch runs in).
    parameters: {state_file: out/scene_state.json}
    ready:
      services: [/scene/get_scene, /scene/apply_reparent]
      timeout: 60.0
    restart: {policy: on-failure, max_restarts: 3, backoff: 1.0, backoff_max: 10.0}
    required: true

  # The MuJoCo simulation standing in for the Baxter: /joint_states at 1 kHz, /clock,
  # the true object poses; takes /joint_commands; grasps follow the scene's reparents.
  - name: sim
    package: tmkit_sim
    executable: sim_node
    param_files: [../sim_node.yaml]
    # Each step waits (up to 1 s) for the controller's answer to the last joint state:
    # on a busy machine the simulation slows down rather than the robot falling behind
    # its trajectory (see config/sim_node.yaml).
    parameters: {command_sync_timeout: 1.0}
    ready:
      services: [/sim/reset]
      topics: [/joint_states]
      timeout: 180.0   # a cold start converts the robot's meshes (cached afterwards)
    required: true

  # The 1 kHz controller: executes plans (/control/execute) and joint trajectories
  # (/control/follow_joint_trajectory) with the QP correction layer. On the simulation's
  # clock (/clock), as controllers of a simulated robot are: it ticks on each joint state
  # (1 kHz of simulated time), so a simulation that falls behind the wall clock on a
  # loaded machine slows the trajectories with it instead of leaving them behind. On
  # the real robot (no /clock) it runs its own 1 kHz loop on the monotonic clock.
  - name: control
    package: tmkit_control
    executable: control_node
    param_files: [../control_node.yaml]
    parameters: {use_sim_time: true}
    ready:
      actions: [/control/execute, /control/follow_joint_trajectory]
      timeout: 120.0
    required: true

  # The task-motion planner: serves /planner/plan for the domains registered in
  # config/planner_domains.yaml.
  - name: planner
    package: tmkit_planner
    executable: planner_node
    param_files: [../planner_node.yaml]
    after: [scene]
    ready:
      actions: [/planner/plan]
      timeout: 120.0
    required: true
