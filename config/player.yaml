# Parameters of the player node (tmkit_bag player): an MCAP recording back onto DDS
# with its original timing and QoS.
#   player --ros-args --params-file config/player.yaml -p input:=out/run.mcap
/**:  # whatever the node is named
  ros__parameters:
    # The MCAP file to play (required).
    input: out/recording.mcap
    # Playback speed: 1.0 is real time, 2.0 twice as fast.
    rate: 1.0
    # Start this far into the recording, s (latched topics get their state at that time).
    start_offset: 0.0
    # Play again from start_offset after the end, until stopped.
    loop: false
    # Publish /clock (rosgraph_msgs/Clock) following the recorded time, at clock_rate Hz.
    publish_clock: true
    clock_rate: 100.0
    # Regular expressions over whole topic names; "" matches no topic.
    include: [".*"]
    exclude: [""]
    # Hold the start until every played topic has a subscriber, at most wait_timeout s.
    wait_for_subscribers: false
    wait_timeout: 10.0
    # Wait this long before the first message, s.
    start_delay: 0.0
    # Least history depth of volatile topics' publishers, messages.
    min_depth: 100
