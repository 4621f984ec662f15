# Setting the table (the seed's running example, Figs. 1 and 9): the Baxter takes two
# glasses and two bowls from the shelves and places them at two place settings, the left
# arm on the left, the right arm on the right. Planned through the planner node, executed
# in the MuJoCo simulation through the control node, everything recorded and drawn.
# This is the main job: `make demo`.
description: Setting the table with the Baxter, planned and executed in simulation
graph: ../graphs/default.yaml
parameters:
  recorder: {output: "{out}/recording.mcap"}
  scene:
    scene_files: [config/domains/table/table-start.robray]
    state_file: "{out}/scene_state.json"
  # The default graph runs the controller on the simulation's clock and the simulation
  # waits for the controller's answers (config/graphs/default.yaml). At half real time
  # the controller also has twice the wall time per simulated step: on a loaded machine
  # its commands otherwise fell behind the reference by up to the path tolerance.
  sim: {real_time_factor: 0.5}
stages: [scene, plan, execute, render]
# s for the graph to come up: a cold start converts the robot's meshes, and a loaded
# machine (seen: load 30 on two cores) took over 120 s.
up_timeout: 300
plan: {domain: table, problem: table, timeout: 300}
