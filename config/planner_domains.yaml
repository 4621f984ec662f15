# The domains the planner node serves (its `domains_file` parameter). Paths are
# relative to this file. Each domain names its scene (the robot and the objects: the
# geometry planning uses; the scene node's current scene gives where things are), its
# PDDL domain and its semantics, and registers problems (a goal scene, fact files or
# goal facts) and goal scenes that a goal may name. `defaults` are planning options.
domains:
  sussman:
    description: The Sussman anomaly on the Baxter (right arm, 0.1 m table grid).
    scene_files: [domains/sussman/sussman-start.robray]
    pddl: domains/grid-blocksworld/domain.pddl
    semantics: domains/blocks/semantics.py
    default_problem: sussman
    problems:
      sussman:
        description: block_a on block_b on block_c, block_c in table cell (-2, -2).
        goal_scene: [domains/sussman/sussman-goal.robray]
      sussman-from-file:
        description: the same, from the domain's own start scene (not the live scene).
        start_scene: [domains/sussman/sussman-start.robray]
        goal_scene: [domains/sussman/sussman-goal.robray]
      c-aside:
        description: only block_a on block_b; block_c goes wherever the planner likes.
        goal_facts: ["(= (POSITION block_a) block_b)"]
    goal_scenes:
      tower: [domains/sussman/sussman-goal.robray]
    defaults: {max_steps: 10, motion_timeout: 3.0}

  sussman-legacy:
    description: The Sussman anomaly with the original TMKit's style of semantics script.
    scene_files: [domains/sussman/sussman-start.robray]
    pddl: domains/grid-blocksworld/domain.pddl
    semantics: domains/legacy/tm-blocks.py
    default_problem: sussman
    problems:
      sussman:
        goal_scene: [domains/sussman/sussman-goal.robray]

  blocks:
    description: Blocksworld with 3 to 8 blocks on the Baxter (scenes from generate_scenes.py).
    scene_files: [domains/blocks/blocks-4-start.robray]
    pddl: domains/grid-blocksworld/domain.pddl
    semantics: domains/blocks/semantics.py
    default_problem: blocks-4
    problems:
      blocks-3: {goal_scene: [domains/blocks/blocks-3-goal.robray]}
      blocks-4: {goal_scene: [domains/blocks/blocks-4-goal.robray]}
      blocks-5: {goal_scene: [domains/blocks/blocks-5-goal.robray]}
      blocks-6: {goal_scene: [domains/blocks/blocks-6-goal.robray]}
      blocks-7: {goal_scene: [domains/blocks/blocks-7-goal.robray]}
      blocks-8: {goal_scene: [domains/blocks/blocks-8-goal.robray]}
      blocks-4-from-file:
        start_scene: [domains/blocks/blocks-4-start.robray]
        goal_scene: [domains/blocks/blocks-4-goal.robray]
    defaults: {max_steps: 16}

  table:
    description: Setting a table with the Baxter (the seed's Figs. 1 and 9) - two glasses and two bowls from the shelves to two place settings, each arm on its own side.
    scene_files: [domains/table/table-start.robray]
    pddl: domains/table/domain.pddl
    semantics: domains/table/semantics.py
    default_problem: table
    problems:
      table:
        description: each setting gets its glass and its bowl (glass_a, bowl_a left; glass_b, bowl_b right).
        goal_scene: [domains/table/table-goal.robray]
      table-from-file:
        description: the same, from the domain's own start scene (not the live scene).
        start_scene: [domains/table/table-start.robray]
        goal_scene: [domains/table/table-goal.robray]
      left-only:
        description: only the left setting; the right items stay on their shelf.
        goal_facts: ["(AT glass_a left_setting_glass)", "(AT bowl_a left_setting_bowl)"]
    goal_scenes:
      set: [domains/table/table-goal.robray]
    defaults: {max_steps: 12, motion_timeout: 3.0}
