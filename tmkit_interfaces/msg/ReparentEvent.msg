# A frame moved to a new parent in the scene graph, keeping its absolute pose
# (a grasp, when the new parent is a gripper frame; a release, when it is a surface).

std_msgs/Header header               # stamp: when the reparent took effect; frame_id: the global root frame
uint64 revision                      # scene revision after the change
string frame                         # the frame that moved
string old_parent                    # its parent before
string new_parent                    # its parent after
geometry_msgs/Transform transform    # new T_new_parent_frame, m and unit quaternion
