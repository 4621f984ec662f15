# How far a joint may deviate from its setpoint. 0 = the server's default; -1 = no limit.
string name
float64 position      # rad or m
float64 velocity      # rad/s or m/s
float64 acceleration  # rad/s² or m/s²
