# State of the trajectory-tracking controller, published below the loop rate
# (in the manner of control_msgs/JointTrajectoryControllerState).

std_msgs/Header header               # stamp: controller time of the sample
string[] joint_names                 # the controlled joints, in the order of the points below
trajectory_msgs/JointTrajectoryPoint reference  # interpolated reference: rad, rad/s, rad/s²
trajectory_msgs/JointTrajectoryPoint feedback   # measured state: rad, rad/s
trajectory_msgs/JointTrajectoryPoint error      # reference - feedback: rad, rad/s
trajectory_msgs/JointTrajectoryPoint output     # command sent: positions rad (velocities rad/s)
float64 workspace_error              # norm of the end-effector position error the QP corrects, m
bool holding                         # true when holding position (no active trajectory, a fault or a cancel)
string fault                         # empty, or why the controller is holding (e.g. "joint states stale")
