"""Recording every topic of the graph to MCAP, and replaying MCAP files onto DDS."""
