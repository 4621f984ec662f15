# Setting the table (the seed's running example, Figs. 1 and 9): the Baxter takes two
# glasses and two bowls from the shelves and places them at two place settings, the left
# arm on the left, the right arm on the right. Planned through the planner node, executed
# in the MuJoCo simulation through the control node, everything recorded.
description: Setting the table with the Baxter, planned and executed in simulation
graph: ../graphs/default.yaml
parameters:
  recorder: {output: "{out}/recording.mcap"}
  scene: {scene_files: [config/domains/table/table-start.robray]}
  # The controller on simulated time, driven by the simulation's joint states: on a
  # loaded machine the paced simulation stalls or falls behind the wall clock (seen
  # here: 50-160 ms without a state at a load of 15-20 on two cores), and a controller on
  # the wall clock runs its reference ahead of the simulated robot by more than the path
  # tolerance. (test/integration/test_control_node.py runs its rigs so for that reason.)
  control: {use_sim_time: true}
  # The simulation at half real time: the controller answering each joint state then has
  # twice the wall time per simulated step. At full speed on the loaded machine its
  # commands fell behind the reference (right_e1 by 0.1 rad, the path tolerance).
  sim: {real_time_factor: 0.5}
stages: [scene, plan, execute]
# s for the graph to come up: a cold start converts the robot's meshes, and a loaded
# machine (seen: load 30 on two cores) took over 120 s.
up_timeout: 300
plan: {domain: table, problem: table, timeout: 300}
