# Setting the table (the seed's running example, Figs. 1 and 9): the Baxter takes two
# glasses and two bowls from the shelves and places them at two place settings, the left
# arm on the left, the right arm on the right. Planned through the planner node, executed
# in the MuJoCo simulation through the control node, everything recorded.
description: Setting the table with the Baxter, planned and executed in simulation
graph: ../graphs/default.yaml
parameters:
  recorder: {output: "{out}/recording.mcap"}
  scene: {scene_files: [config/domains/table/table-start.robray]}
stages: [scene, plan, execute]
plan: {domain: table, problem: table, timeout: 300}
