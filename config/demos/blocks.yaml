# Blocksworld with four blocks on the Baxter: plan through the planner node, execute in
# the MuJoCo simulation through the control node, record everything, draw the run.
description: Blocksworld with 4 blocks on the Baxter, planned and executed in simulation
graph: ../graphs/default.yaml
parameters:
  recorder: {output: "{out}/recording.mcap"}
  scene:
    scene_files: [config/domains/blocks/blocks-4-start.robray]
    state_file: "{out}/scene_state.json"
stages: [scene, plan, execute, render]
plan: {domain: blocks, problem: blocks-4, timeout: 600}
