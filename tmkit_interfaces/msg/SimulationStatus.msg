# State of the simulation.

std_msgs/Header header               # stamp: wall time of the report
builtin_interfaces/Time sim_time     # simulated time
float64 real_time_factor             # simulated seconds per wall second over the last window
bool lockstep                        # true: advances only on StepSimulation; false: paced to the wall clock
uint64 steps                         # physics steps since the last reset
float64 timestep                     # physics step, s
