# Parameters of the scene node (tmkit_scene scene_node). Relative paths are relative to
# the node's working directory (the TMKit checkout when started by `tmkit launch`).
scene:
  ros__parameters:
    # Scene sources in order: URDF, .robray scene files, SRDF, or one compiled .tmks
    # (`tmkit scene compile ... -o scene.tmks` for the fastest start).
    scene_files: ["config/scenes/baxter/baxter-blocks.robray"]
    # Extra directories searched for package:// URIs (the Python environment's
    # cmeel.prefix/share, where example-robot-data lives, is always searched).
    package_dirs: [""]
    # The global root frame: the TF parent of every top-level frame.
    root_frame: world
    # Rate of /tf for the joints and the movable objects, Hz.
    publish_rate: 30.0
    # Frames with geometry of this type are movable objects (published on /tf).
    movable_type: moveable
    # Where the scene revision and the frames moved since load (grasps) are kept, rewritten
    # atomically before each reparent or reset is answered; empty: not kept. A node
    # restarted in the same launch restores it (the default graph sets one).
    state_file: ""
