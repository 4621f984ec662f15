# Timing of the 1 kHz control loop over the last reporting window (like ros2_control's
# controller statistics).

std_msgs/Header header               # stamp: end of the window
float64 window                       # length of the window, s
float64 target_period                # configured loop period, s
float64 rate                         # achieved loop rate, Hz
float64 period_mean                  # mean loop period, s
float64 period_p50                   # median loop period, s
float64 period_p99                   # 99th percentile loop period, s
float64 period_max                   # longest loop period, s
float64 exec_p99                     # 99th percentile time spent in one update, s
float64 qp_p50                       # median QP solve time, s
float64 qp_p99                       # 99th percentile QP solve time, s
uint64 cycles                        # loop cycles in the window
uint64 overruns                      # cycles whose period exceeded the target by more than 10 %
uint64 total_cycles                  # cycles since the controller started
uint64 total_overruns                # overruns since the controller started
string scheduling                    # how the loop thread is scheduled, e.g. "SCHED_FIFO 80", or
                                     # "SCHED_OTHER (...)" when real-time priority was refused
