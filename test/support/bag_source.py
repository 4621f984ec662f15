"""A small real ROS 2 node that publishes what a running robot graph publishes, for the
recording tests and the recorder benchmark.

It publishes, on the domain of its environment:

- ``/robot_description`` (``std_msgs/String``, transient local, depth 1): once, before
  anything else, so a recorder that subscribes later receives it only if it subscribes
  latched;
- ``/joint_states`` (``sensor_msgs/JointState``, the 17 actuated Baxter joints) at
  ``--rate`` Hz, reliable, depth 100;
- ``/tf`` (``tf2_msgs/TFMessage``, 3 transforms) at ``--tf-rate`` Hz, reliable, depth 100
  (the /tf convention); with ``--depth N`` both keep N messages instead, with
  ``--depth 0`` every message until all subscribers have acknowledged it (keep all);
- with ``--sensor-topic``, ``/imu/data`` (``sensor_msgs/Imu``) at 100 Hz with the sensor
  data QoS (best effort, depth 5), as IMU and camera drivers publish;
- with ``--action-topics``, what an action server of ``tmkit_interfaces/action/Plan``
  named ``/plan`` publishes: ``/plan/_action/feedback`` (``Plan_FeedbackMessage``) at
  50 Hz and ``/plan/_action/status`` (``action_msgs/GoalStatusArray``, latched) at 5 Hz.

With ``--wait-for-subscribers`` it starts the periodic topics only once each has a
matched subscription (so a recorder's discovery delay loses nothing). It publishes for
``--duration`` seconds on absolute deadlines, waits until every reliable message is
acknowledged, writes the number of messages it published per topic to ``--counts``
(JSON, atomically), then keeps running (the latched message stays available) until
SIGINT or SIGTERM. Stopped before the end, it writes no counts.

    python test/support/bag_source.py --duration 5 --counts out/counts.json
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import tempfile
import time
from pathlib import Path

BAXTER_JOINTS = (
    "head_pan",
    *(f"left_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")),
    *(f"right_{j}" for j in ("s0", "s1", "e0", "e1", "w0", "w1", "w2")),
    "l_gripper_l_finger_joint",
    "r_gripper_l_finger_joint",
)
TF_CHILDREN = ("base", "left_gripper", "right_gripper")
ROBOT_DESCRIPTION = '<robot name="baxter"><link name="base"/></robot>'


def _write_atomically(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    with os.fdopen(fd, "w") as handle:
        handle.write(text)
    os.replace(tmp, path)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=5.0, help="seconds of publishing")
    parser.add_argument("--rate", type=float, default=1000.0, help="/joint_states rate, Hz")
    parser.add_argument("--tf-rate", type=float, default=1000.0, help="/tf rate, Hz")
    parser.add_argument("--counts", type=Path, required=True, help="JSON file of counts")
    parser.add_argument("--wait-for-subscribers", action="store_true")
    parser.add_argument("--action-topics", action="store_true")
    parser.add_argument("--sensor-topic", action="store_true")
    parser.add_argument(
        "--depth", type=int, default=100, help="history of the reliable streams; 0 keeps all"
    )
    args = parser.parse_args(argv)

    import rclpy
    from action_msgs.msg import GoalStatus, GoalStatusArray
    from geometry_msgs.msg import TransformStamped
    from rclpy.duration import Duration
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSProfile,
        ReliabilityPolicy,
        qos_profile_sensor_data,
    )
    from rclpy.signals import SignalHandlerOptions
    from sensor_msgs.msg import Imu, JointState
    from std_msgs.msg import String
    from tf2_msgs.msg import TFMessage

    from tmkit_interfaces.action import Plan

    stopped = [False]  # set by the signal handler (which must not take locks)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda *_: stopped.__setitem__(0, True))
    node = rclpy.create_node("bag_source")
    latched = QoSProfile(
        depth=1,
        reliability=ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL,
    )
    if args.depth > 0:
        stream = QoSProfile(depth=args.depth, reliability=ReliabilityPolicy.RELIABLE)
    else:
        stream = QoSProfile(
            history=HistoryPolicy.KEEP_ALL, depth=1, reliability=ReliabilityPolicy.RELIABLE
        )
    description_pub = node.create_publisher(String, "/robot_description", latched)
    joint_pub = node.create_publisher(JointState, "/joint_states", stream)
    tf_pub = node.create_publisher(TFMessage, "/tf", stream)
    description_pub.publish(String(data=ROBOT_DESCRIPTION))
    counts = {"/robot_description": 1, "/joint_states": 0, "/tf": 0}
    periodic = [joint_pub, tf_pub]
    actions = []  # (publisher, message, period s, topic)
    if args.action_topics:
        feedback_pub = node.create_publisher(
            Plan.Impl.FeedbackMessage, "/plan/_action/feedback", stream
        )
        status_pub = node.create_publisher(GoalStatusArray, "/plan/_action/status", latched)
        feedback = Plan.Impl.FeedbackMessage()
        feedback.goal_id.uuid = list(range(16))
        feedback.feedback.phase_name = "motion"
        status = GoalStatusArray(status_list=[GoalStatus(status=GoalStatus.STATUS_EXECUTING)])
        status.status_list[0].goal_info.goal_id.uuid = list(range(16))
        actions = [
            (feedback_pub, feedback, 0.02, "/plan/_action/feedback"),
            (status_pub, status, 0.2, "/plan/_action/status"),
        ]
        periodic += [feedback_pub, status_pub]
    if args.sensor_topic:
        imu_pub = node.create_publisher(Imu, "/imu/data", qos_profile_sensor_data)
        imu = Imu()
        imu.header.frame_id = "imu_link"
        imu.orientation.w = 1.0
        actions.append((imu_pub, imu, 0.01, "/imu/data"))
        periodic.append(imu_pub)
    counts.update({topic: 0 for *_, topic in actions})
    print("bag_source: published /robot_description", flush=True)

    if args.wait_for_subscribers:
        while not stopped[0] and any(p.get_subscription_count() == 0 for p in periodic):
            time.sleep(0.01)
    print("bag_source: publishing", flush=True)

    joint_msg = JointState(name=list(BAXTER_JOINTS))
    transforms = [TransformStamped(child_frame_id=c) for c in TF_CHILDREN]
    for t in transforms:
        t.header.frame_id = "world"
    tf_msg = TFMessage(transforms=transforms)
    n = len(BAXTER_JOINTS)
    joint_period = 1.0 / args.rate
    tf_period = 1.0 / args.tf_rate
    start = time.monotonic()
    end = start + args.duration
    next_joint = next_tf = start
    next_action = [start] * len(actions)
    while not stopped[0]:
        now = time.monotonic()
        if now >= end:
            break
        if now >= next_joint:
            k = counts["/joint_states"]
            t = k * joint_period
            joint_msg.header.stamp = node.get_clock().now().to_msg()
            joint_msg.position = [0.3 * math.sin(0.5 * t + i) for i in range(n)]
            joint_msg.velocity = [0.15 * math.cos(0.5 * t + i) for i in range(n)]
            joint_msg.effort = [float(k % 1000)] * n
            joint_pub.publish(joint_msg)
            counts["/joint_states"] = k + 1
            next_joint += joint_period
        if now >= next_tf:
            stamp = node.get_clock().now().to_msg()
            for i, tr in enumerate(tf_msg.transforms):
                tr.header.stamp = stamp
                tr.transform.translation.x = 0.1 * i + 1e-6 * counts["/tf"]
                tr.transform.rotation.w = 1.0
            tf_pub.publish(tf_msg)
            counts["/tf"] += 1
            next_tf += tf_period
        for i, (publisher, message, period, topic) in enumerate(actions):
            if now >= next_action[i]:
                publisher.publish(message)
                counts[topic] += 1
                next_action[i] += period
        sleep_for = min(next_joint, next_tf, *next_action) - time.monotonic()
        if sleep_for > 0.0002:
            time.sleep(sleep_for - 0.0001)

    if stopped[0]:  # stopped before the end: no counts (and no wait for a dead reader)
        node.destroy_node()
        rclpy.try_shutdown()
        return 0
    for publisher in (*periodic, description_pub):
        publisher.wait_for_all_acked(Duration(seconds=10.0))
    _write_atomically(args.counts, json.dumps(counts, indent=2, sort_keys=True))
    print(f"bag_source: done {json.dumps(counts, sort_keys=True)}", flush=True)
    while not stopped[0]:
        time.sleep(0.05)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
