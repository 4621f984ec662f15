# Parameters of the recorder node (tmkit_bag recorder): every topic of the graph into
# one MCAP file that rosbag2 (`ros2 bag info/play`) and Foxglove read.
#   recorder --ros-args --params-file config/recorder.yaml -p output:=out/run.mcap
/**:  # whatever the node is named (the launcher may rename it)
  ros__parameters:
    # The MCAP file. Never overwritten: if it exists, run_1.mcap, run_2.mcap... is used.
    output: out/recording.mcap
    # Regular expressions over whole topic names. No include pattern: every topic.
    include: [".*"]
    # Topics not recorded even when included; "" matches no topic.
    exclude: [""]
    # Chunk compression: zstd, lz4 or none.
    compression: zstd
    # A chunk is closed (compressed, written, safe from a crash) at this many bytes of
    # records, B...
    chunk_bytes: 4194304
    # ...or this long after its first message, s, whichever comes first.
    chunk_seconds: 1.0
    # How often the graph is polled for new topics, s.
    discovery_period: 0.25
    # How often the subscriptions are emptied into the writer thread, s.
    take_period: 0.005
    # History depth of each subscription, messages (covers stalls of take_period).
    history_depth: 1000
