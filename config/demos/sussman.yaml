# The Sussman anomaly on the Baxter: plan through the planner node, execute in the
# MuJoCo simulation through the control node, record everything.
description: The Sussman anomaly on the Baxter, planned and executed in simulation
graph: ../graphs/default.yaml
parameters:
  recorder: {output: "{out}/recording.mcap"}
  scene:
    scene_files: [config/domains/sussman/sussman-start.robray]
    state_file: "{out}/scene_state.json"
stages: [scene, plan, execute, render]
plan: {domain: sussman, problem: sussman, timeout: 300}
