"""Temporary ament prefixes for launcher tests: a package index entry and executables
under ``lib/<pkg>/``, exactly where ``ros2 run`` (and ``tmkit launch``) look.

``demo_node`` is a small real rclpy node (run by this venv's Python) that can offer a
std_srvs/Trigger service, a tmkit_interfaces/Execute action server and a std_msgs/String
publisher, start slowly, exit on its own, ignore SIGINT, and leave a helper process in its
process group. ``plain_process`` is the same kind of script without ROS, for tests of the
supervisor alone.
"""

from __future__ import annotations

import os
import stat
import sys
from collections.abc import Mapping
from pathlib import Path

DEMO_NODE = r"""
import argparse, os, signal, subprocess, sys, time

import rclpy
from rclpy.utilities import remove_ros_args

parser = argparse.ArgumentParser()
parser.add_argument("--service", action="append", default=[])
parser.add_argument("--action", action="append", default=[])
parser.add_argument("--topic", action="append", default=[])
parser.add_argument("--startup-delay", type=float, default=0.0)  # before rclpy.init
parser.add_argument("--offer-delay", type=float, default=0.0)  # node up, services later
parser.add_argument("--exit-after", type=float, default=None)
parser.add_argument("--exit-code", type=int, default=0)
parser.add_argument("--ignore-sigint", action="store_true")
parser.add_argument("--helper", action="store_true")  # a child process in our group
parser.add_argument("--print-params", action="store_true")
parser.add_argument("--pid-file", default=None)
args = parser.parse_args(remove_ros_args(sys.argv)[1:])

if args.pid_file:
    with open(args.pid_file, "a") as f:
        f.write(f"{os.getpid()}\n")
if args.helper:
    helper = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(3600)"])
    if args.pid_file:
        with open(args.pid_file, "a") as f:
            f.write(f"{helper.pid}\n")
if args.ignore_sigint:
    signal.signal(signal.SIGINT, signal.SIG_IGN)
time.sleep(args.startup_delay)

from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

handlers = SignalHandlerOptions.NO if args.ignore_sigint else SignalHandlerOptions.ALL
rclpy.init(args=sys.argv, signal_handler_options=handlers)
node = Node("demo_node")
print(f"hello from {node.get_fully_qualified_name()} pid {os.getpid()}", flush=True)
print("a line on stderr", file=sys.stderr, flush=True)
if args.print_params:
    for name in sorted(node._parameter_overrides):
        value = node._parameter_overrides[name].value
        print(f"param {name} = {value!r}", flush=True)
keep = []

def offer():
    from std_msgs.msg import String
    from std_srvs.srv import Trigger
    for name in args.service:
        keep.append(node.create_service(Trigger, name, lambda req, res: res))
    if args.action:
        from rclpy.action import ActionServer
        from tmkit_interfaces.action import Execute
        for name in args.action:
            keep.append(ActionServer(node, Execute, name, lambda goal: Execute.Result()))
    for name in args.topic:
        pub = node.create_publisher(String, name, 10)
        keep.append(pub)
        keep.append(node.create_timer(0.1, lambda p=pub: p.publish(String(data="x"))))
    node.get_logger().info("offering everything")

if args.offer_delay > 0:
    once = []
    def later():
        if not once:
            once.append(1)
            offer()
    keep.append(node.create_timer(args.offer_delay, later))
else:
    offer()
if args.exit_after is not None:
    def leave():
        node.get_logger().info(f"leaving with exit code {args.exit_code}")
        os._exit(args.exit_code)
    keep.append(node.create_timer(args.exit_after, leave))
try:
    rclpy.spin(node)
except (KeyboardInterrupt, ExternalShutdownException):
    pass
print("demo node stopped cleanly", flush=True)
"""

PLAIN_PROCESS = r"""
import argparse, os, signal, subprocess, sys, time

parser = argparse.ArgumentParser()
parser.add_argument("--lines", type=int, default=1)
parser.add_argument("--exit-after", type=float, default=None)
parser.add_argument("--exit-code", type=int, default=0)
parser.add_argument("--ignore", action="append", default=[])  # SIGINT, SIGTERM
parser.add_argument("--helper", action="store_true")
parser.add_argument("--pid-file", default=None)
parser.add_argument("--no-newline", action="store_true")
parser.add_argument("--touch", default=None)  # create this file after --touch-after s
parser.add_argument("--touch-after", type=float, default=0.0)
args, rest = parser.parse_known_args()

pids = [os.getpid()]
if args.helper:
    pids.append(subprocess.Popen([sys.executable, "-c", "import time; time.sleep(3600)"]).pid)
if args.pid_file:
    with open(args.pid_file, "a") as f:
        f.write("".join(f"{p}\n" for p in pids))
for name in args.ignore:
    signal.signal(getattr(signal, name), signal.SIG_IGN)
stopping = []
def stop(signum, frame):
    print(f"got {signal.Signals(signum).name}", flush=True)
    stopping.append(signum)
for name in ("SIGINT", "SIGTERM"):
    if name not in args.ignore:
        signal.signal(getattr(signal, name), stop)
for i in range(args.lines):
    print(f"line {i} argv {' '.join(rest)}", flush=True)
print("to stderr", file=sys.stderr, flush=True)
if args.no_newline:
    sys.stdout.write("no newline at the end")
    sys.stdout.flush()
start = time.monotonic()
while not stopping:
    if args.touch and time.monotonic() - start >= args.touch_after:
        open(args.touch, "w").close()
        args.touch = None
    if args.exit_after is not None and time.monotonic() - start >= args.exit_after:
        sys.exit(args.exit_code)
    time.sleep(0.01)
sys.exit(0)
"""


def make_prefix(root: Path, packages: Mapping[str, Mapping[str, str]]) -> Path:
    """An ament prefix at ``root``: for each package, its index marker and executables
    (name -> Python source, run by this interpreter). Returns ``root``."""
    index = root / "share" / "ament_index" / "resource_index" / "packages"
    index.mkdir(parents=True, exist_ok=True)
    for package, executables in packages.items():
        (index / package).write_text("")
        lib = root / "lib" / package
        lib.mkdir(parents=True, exist_ok=True)
        for name, source in executables.items():
            path = lib / name
            path.write_text(f"#!{sys.executable}\n{source}")
            path.chmod(path.stat().st_mode | stat.S_IXUSR | stat.S_IXGRP | stat.S_IXOTH)
    return root


def with_prefix(env: Mapping[str, str], prefix: Path) -> dict[str, str]:
    """``env`` with ``prefix`` first in ``AMENT_PREFIX_PATH``."""
    out = dict(env)
    rest = out.get("AMENT_PREFIX_PATH", "")
    out["AMENT_PREFIX_PATH"] = str(prefix) + (os.pathsep + rest if rest else "")
    return out


def process_alive(pid: int) -> bool:
    """Whether ``pid`` is a live process (a zombie counts as gone)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            state = f.read().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError):
        return False
    return state not in ("Z", "X")
