# Parameters of the control node (tmkit_control control_node): the 1 kHz tracking loop,
# its QP correction layer, plan execution and FollowJointTrajectory.
control:
  ros__parameters:
    rate: 1000.0                 # loop rate, Hz
    # Scene: empty = ask the scene node (/scene/get_scene, waiting up to scene_timeout s);
    # or the same sources the scene node loads.
    scene_files: [""]
    package_dirs: [""]
    scene_timeout: 30.0
    joints: [""]                 # controlled joints; empty = every variable of the scene
    # One gripper per end effector: the frame a grasped object hangs under, the finger
    # joint that closes it, and its open / closed positions (empty = the joint's upper /
    # lower limit), finger speed (m/s).
    end_effectors: ["end_effector_grasp", "left_end_effector_grasp"]
    gripper_joints: ["r_gripper_l_finger_joint", "l_gripper_l_finger_joint"]
    gripper_speed: 0.05
    # Acceleration limits (URDF has none): each joint's velocity limit over acceleration_time
    # s, as the motion planner times its paths with 0.5 s (0.4 here: 25 % more, room to
    # catch up); or one acceleration_limit (rad/s², m/s²) for every joint when above 0.
    acceleration_time: 0.4
    acceleration_limit: 0.0
    velocity_scale: 1.0          # fraction of the URDF velocity limits used
    speed_scale: 0.5             # timing of untimed plan motions, fraction of the limits
    state_timeout: 0.020         # s without a joint state before the motion pauses (a fault)
    lost_timeout: 1.0            # s of such a fault before the motion fails (STATE_LOST)
    pause_time: 0.2              # s for a motion to slow to a pause, and to resume
    # Default tolerances (a goal's own values win; 0 there means these).
    start_tolerance: 0.05        # rad: plan start vs measured
    path_tolerance: 0.1          # rad: tracking error while moving
    goal_tolerance: 0.01         # rad: at the end of a motion
    goal_time_tolerance: 1.0     # s after a motion's end to come within goal_tolerance
    # The correction QP: workspace gain (1/s), weights of the workspace rows relative to
    # the joint term (per (m/s)², per (rad/s)²), regularization λ.
    workspace_gain: 20.0
    position_weight: 100.0
    orientation_weight: 10.0
    regularization: 0.0001
    correction_limit: 0.05       # m: objects farther than this from the plan are not grasped
    correction_ramp: 0.8         # fraction of an approach over which the correction blends in
    grasp_tolerance: 0.01        # m: object in the hand vs where the plan holds it
    drop_tolerance: 0.05         # m: a held object this far from where it was held has left the hand
    # The loop thread: busy-wait before each deadline (s), SCHED_FIFO priority (0 = do not
    # ask; refused silently where not permitted), the interpreter's switch interval (s).
    busy_wait: 0.00005
    realtime_priority: 80
    # The loop's process on this CPU only (-1: any), and the CPU wake-up latency (µs) held
    # while it runs through /dev/cpu_dma_latency (-1: not asked; 0: idle CPUs poll, which
    # on a virtual machine spares each wake-up the hypervisor). Wall-clock loop only.
    loop_cpu: -1
    cpu_latency: 0
    switch_interval: 0.0001
    state_rate: 50.0             # /control/state, Hz
    statistics_period: 1.0       # /control/statistics window, s
    object_poses_topic: /sim/object_poses
