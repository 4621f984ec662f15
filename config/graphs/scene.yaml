# The scene graph alone: the recorder and the scene node (the scene demo).
#   tmkit launch config/graphs/scene.yaml
# Every key is described in src/tmkit/launch/graph_file.py. Paths are relative to this
# file.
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
    # one continues in a new file (run_1.mcap, ...).
    restart: {policy: on-failure, max_restarts: 3, backoff: 1.0, backoff_max: 10.0}
    required: true

  # The scene: loads the scene files, publishes /robot_description, /tf_static, /tf,
  # the scene graph and its markers, and serves reparents (grasps and releases).
  - name: scene
    package: tmkit_scene
    executable: scene_node
    param_files: [../scene_node.yaml]
    ready:
      services: [/scene/get_scene, /scene/apply_reparent]
      timeout: 60.0
    restart: {policy: on-failure, max_restarts: 3, backoff: 1.0, backoff_max: 10.0}
    required: true
