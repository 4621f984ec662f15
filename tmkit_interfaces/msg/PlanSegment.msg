# One executable piece of a plan step: a motion, a reparent of a frame, or a change of the
# contacts the scene allows.

uint8 MOTION = 0                     # follow `trajectory`
uint8 REPARENT = 1                   # move `frame` under `new_parent`, keeping its absolute pose
uint8 CONTACTS = 2                   # from here on allow `allow_contacts`, no longer `end_contacts`

uint8 kind                           # MOTION, REPARENT or CONTACTS
trajectory_msgs/JointTrajectory trajectory  # MOTION: waypoints over the moved variables (joint_names);
                                            # positions rad or m, velocities rad/s, accelerations rad/s²,
                                            # time_from_start from the start of this segment
string frame                         # REPARENT: the frame to move (e.g. a grasped object)
string new_parent                    # REPARENT: its new parent frame (e.g. a gripper frame)
AllowedCollision[] allow_contacts    # CONTACTS: pairs of frames that may touch from now on (a grasp's)
AllowedCollision[] end_contacts      # CONTACTS: pairs that may no longer touch
