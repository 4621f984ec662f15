# Parameters of the simulation node (tmkit_sim sim_node): a MuJoCo simulation of the
# scene standing in for the robot. Relative paths are relative to the node's working
# directory (the TMKit checkout when started by `tmkit launch`). Times are s, rates Hz.
#
# Interface (see tmkit_sim/tmkit_sim/node.py):
#   publishes /joint_states (sensor_msgs/JointState: all robot joints by URDF name,
#     positions rad or m, velocities, efforts N·m or N), /clock (rosgraph_msgs/Clock),
#     /sim/object_poses (tf2_msgs/TFMessage: true poses of the movable objects in the
#     root frame), /sim/status (tmkit_interfaces/SimulationStatus);
#   subscribes /joint_commands (sensor_msgs/JointState: name + position [+ velocity as
#     feed-forward]; the grippers by l_gripper_l_finger_joint / r_gripper_l_finger_joint,
#     one servo per finger, the mimic fingers follow), /scene/reparent and /scene/graph
#     (grasps: an object put under a frame on the robot's links is welded to it);
#   serves /sim/reset (std_srvs/Trigger), /sim/step (tmkit_interfaces/StepSimulation,
#     lockstep only), /sim/render (tmkit_interfaces/RenderImage, offscreen EGL).
sim:
  ros__parameters:
    # Empty: build the model from the scene the scene node serves (/scene/get_scene).
    # Otherwise the scene sources in order, as for the scene node (runs alone).
    scene_files: [""]
    # Extra directories searched for package:// URIs (meshes, URDF).
    package_dirs: [""]
    # The global root frame (object poses are given in it).
    root_frame: world
    # How long to wait for /scene/get_scene at start, s.
    scene_timeout: 30.0

    # paced: follow the wall clock at real_time_factor; lockstep: advance only on
    # /sim/step (deterministic tests).
    mode: paced
    real_time_factor: 1.0
    # Lockstep only: > 0 makes every step wait (up to this many wall seconds) for a
    # command that arrived after the last published joint state (a controller that
    # answers each state then runs in lockstep with the simulation). 0: do not wait.
    lockstep_command_timeout: 0.0
    # Paced mode: > 0 makes each step wait (up to this many wall seconds) for the
    # controller's answer to the last joint state while a controller answers, so a
    # controller delayed by a busy machine slows the simulation instead of falling behind
    # it. 0: the simulation never waits.
    command_sync_timeout: 0.0

    # Publication rates, Hz of simulated time (status: of wall time).
    joint_state_rate: 1000.0
    clock_rate: 1000.0
    object_pose_rate: 100.0
    status_rate: 10.0

    # Physics step, s (implicitfast integrator).
    timestep: 0.001
    # Geometry of this type makes its frame a movable (free) object.
    movable_type: moveable
    # Position servos: "PATTERN KP KV" per joint-name pattern (fnmatch), first match
    # wins; kp N·m/rad or N/m, kv N·m·s/rad or N·s/m. Forces are limited to the URDF
    # efforts. The Baxter's gains; the last entry is the fallback for other joints.
    servo_gains:
      - "*_s[01] 800 40"
      - "*_e[01] 600 30"
      - "*_w[01] 200 8"
      - "*_w2 100 4"
      - "*_finger_joint 2000 20"
      - "head_pan 100 10"
      - "* 100 10"
    # Cancel gravity on the robot's links (the objects keep their weight).
    gravity_compensation: true
    # Rotor inertia added to every joint, kg·m² or kg.
    armature: 0.01
    # Objects: density kg/m³ (a 5 cm block: 87.5 g) and friction (sliding, torsional,
    # rolling).
    object_density: 700.0
    friction: [1.0, 0.005, 0.0001]

    # Perturbation on purpose: objects start away from where the scene believes them.
    # Per object [dx, dy, dz] m in the root frame, or [dx, dy, dz, roll, pitch, yaw]
    # (m, rad about the object's axes), e.g.
    #   object_offsets:
    #     block_a: [0.02, 0.0, 0.0]
    # and/or a random offset uniform in ±random_offset m in x and y, drawn with seed.
    random_offset: 0.0
    seed: 0
    # Start values of configuration variables (rad or m) other than the scene's, e.g.
    #   start_positions:
    #     right_s1: -0.5

    # Converted meshes and compiled models; empty: $XDG_CACHE_HOME/tmkit or
    # ~/.cache/tmkit.
    cache_dir: ""
    # Shadows in rendered images (about 3x slower on the CPU).
    render_shadows: false
