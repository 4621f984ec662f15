# The scene demo: the graph comes up, the scene node loads the Baxter and the blocks
# scene, and everything on DDS is recorded to MCAP.
description: Launch the graph, load the Baxter blocks scene, record everything on DDS
graph: ../graphs/scene.yaml
parameters:
  recorder: {output: "{out}/recording.mcap"}
stages: [scene]
