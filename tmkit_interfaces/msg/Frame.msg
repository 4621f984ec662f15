# One frame of the scene graph: a node of the kinematic tree, with its joint to the parent
# and its attached geometry. Frames keep the names of their URDF links and joints.

# Joint types.
uint8 FIXED = 0
uint8 REVOLUTE = 1   # rotation about `axis` by the joint value, rad
uint8 PRISMATIC = 2  # translation along `axis` by the joint value, m

string name                          # unique frame name
string parent                        # name of the parent frame; empty for a child of the global root
uint8 joint_type                     # FIXED, REVOLUTE or PRISMATIC

geometry_msgs/Transform transform    # T_parent_frame at joint value 0 (before the joint motion); m, unit quaternion
geometry_msgs/Vector3 axis           # joint axis in this frame's coordinates (unit vector; unused when FIXED)

string variable                      # configuration variable driving the joint (empty when FIXED)
float64 multiplier                   # joint value = multiplier * configuration[variable] + offset (mimic joints)
float64 offset                       # added to the scaled variable, rad (REVOLUTE) or m (PRISMATIC)

bool has_limits                      # whether the limits below apply to the variable
float64 lower_limit                  # lowest value of the variable, rad or m
float64 upper_limit                  # highest value of the variable, rad or m
float64 velocity_limit               # highest |velocity| of the variable, rad/s or m/s; 0 = unknown
float64 effort_limit                 # highest |effort|, N·m or N; 0 = unknown

Geometry[] geometry                  # geometry attached to this frame, in declaration order
