"""Figures of the simulation on Baxter + a table + 6 blocks (config/scenes/baxter).

    source scripts/env.sh && python bench/bench_sim.py [--quick]

Prints ``figure | goal | measured`` rows:

* model build time: cold (an empty cache: every mesh converted, the model compiled),
  with the meshes cached (compiled again), and fully cached (the compiled model loaded);
* step rate headless (the model alone, and with the node's per-step readings);
* real-time factor in lockstep with the node in the loop: the simulation node as a
  process stepped through ``/sim/step`` by this process, while a controller process
  answers every ``/joint_states`` with a ``/joint_commands`` (free-running, and with
  the per-step handshake ``lockstep_command_timeout``), and the paced mode's factor;
* render time of a 640×480 image, without and with shadows.

Times are medians of repeated runs (the best in brackets); the machine is shared, so
expect noise.
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))

from support.ros import exclusive_domain, ros_env, start_node, wait_until  # noqa: E402

SCENE = ROOT / "config" / "scenes" / "baxter" / "baxter-blocks.robray"

#: A controller stand-in: answers every joint state with a command holding it.
RESPONDER = textwrap.dedent(
    """
    import rclpy
    from rclpy.executors import ExternalShutdownException
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState

    rclpy.init()
    node = rclpy.create_node("bench_controller")
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    commands = node.create_publisher(JointState, "/joint_commands", qos)
    command = JointState()

    def answer(state):
        command.header.stamp = state.header.stamp
        command.name = state.name
        command.position = state.position
        commands.publish(command)

    node.create_subscription(JointState, "/joint_states", answer, qos)
    print("answering", flush=True)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    """
)


def repeat(fn: Callable[[], object], runs: int) -> tuple[float, float]:
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times)


def fmt_time(seconds: tuple[float, float], unit: str) -> str:
    scale = {"s": 1.0, "ms": 1e3, "us": 1e6}[unit]
    return f"{seconds[0] * scale:.3g} {unit} (best {seconds[1] * scale:.3g})"


def build_figures(rows: list[tuple[str, str, str]], work: Path, runs: int) -> None:
    from tmkit.scene.compose import load_scene
    from tmkit.sim import SimOptions, build_model

    load_scene([SCENE], load_meshes=False)  # imports and the OS's file cache warm
    load = repeat(lambda: load_scene([SCENE], load_meshes=False), runs)
    rows.append(("scene load (URDF + scene files, no meshes)", "-", fmt_time(load, "s")))
    graph = load_scene([SCENE], load_meshes=False)
    cold_times, meshes_times, cached_times = [], [], []
    for k in range(runs):
        cache = work / f"cache-{k}"
        options = SimOptions(cache_dir=cache)
        start = time.perf_counter()
        cold = build_model(graph, options)
        cold_times.append(time.perf_counter() - start)
        shutil.rmtree(cache / "mujoco" / "models")
        start = time.perf_counter()
        build_model(graph, options)
        meshes_times.append(time.perf_counter() - start)
        start = time.perf_counter()
        cached = build_model(graph, options)
        cached_times.append(time.perf_counter() - start)
    converted = cold.report.meshes_converted
    assert cached.report.model_cached and cached.report.meshes_converted == 0
    stats = [(statistics.median(t), min(t)) for t in (cold_times, meshes_times, cached_times)]
    rows.append(
        (
            f"model build, cold ({converted} meshes converted, compiled)",
            "-",
            fmt_time(stats[0], "s"),
        )
    )
    rows.append(("model build, meshes cached (compiled)", "-", fmt_time(stats[1], "s")))
    rows.append(
        (
            "model build, cached (compiled model loaded)",
            "< cold / 5",
            f"{fmt_time(stats[2], 'ms')}; cold / cached = {stats[0][0] / stats[2][0]:.0f}x",
        )
    )


def step_figures(rows: list[tuple[str, str, str]], work: Path, seconds: float) -> None:
    from tmkit.scene.compose import load_scene
    from tmkit.sim import SimOptions, Simulation, build_model

    model = build_model(load_scene([SCENE], load_meshes=False), SimOptions(cache_dir=work / "c"))
    sim = Simulation(model)
    steps = int(seconds / model.timestep)
    sim.step(100)
    start = time.perf_counter()
    sim.step(steps)
    alone = steps * model.timestep / (time.perf_counter() - start)
    rows.append(
        (
            "step rate headless, model alone (1 ms steps)",
            "- (notes: 26-28x idle)",
            f"{alone:.1f}x real time ({alone * 1000:.0f} steps/s)",
        )
    )
    n = len(sim.joint_names)
    p, v, e = np.zeros(n), np.zeros(n), np.zeros(n)
    poses = np.zeros((len(sim.object_names), 7))
    targets = np.array(sim.targets)
    start = time.perf_counter()
    for k in range(steps):
        sim.set_targets(targets)
        sim.step(1)
        sim.read_joints(p, v, e)
        if k % 10 == 0:
            sim.read_objects(poses)
    read = steps * model.timestep / (time.perf_counter() - start)
    rows.append(
        ("step rate headless, with per-step command and readings", "-", f"{read:.1f}x real time")
    )


def node_figures(rows: list[tuple[str, str, str]], work: Path, seconds: float) -> None:
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from tmkit_interfaces.msg import SimulationStatus
    from tmkit_interfaces.srv import StepSimulation

    def run(params: list[str], step_batch: int, controller: bool) -> float:
        """Simulated seconds per wall second over ``seconds`` of wall time."""
        with exclusive_domain() as domain:
            env = ros_env(domain)
            ros_args = ["-p", f"scene_files:=['{SCENE}']", "-p", f"cache_dir:={work / 'c'}"]
            for p in params:
                ros_args += ["-p", p]
            sim = start_node("tmkit_sim", "sim_node", env, work, ros_args=ros_args, name="sim")
            responder = None
            context = rclpy.context.Context()
            rclpy.init(context=context, domain_id=domain)
            node = rclpy.create_node("bench_stepper", context=context)
            executor = SingleThreadedExecutor(context=context)
            executor.add_node(node)
            try:
                wait_until(lambda: "simulation ready" in sim.log(), 120, "the simulation node")
                if controller:
                    log = (work / "controller.log").open("wb")
                    responder = subprocess.Popen(
                        [sys.executable, "-c", RESPONDER],
                        env=env,
                        stdout=log,
                        stderr=subprocess.STDOUT,
                    )
                    wait_until(
                        lambda: b"answering" in (work / "controller.log").read_bytes(),
                        60,
                        "the controller",
                    )
                    time.sleep(1.0)  # discovery
                if step_batch == 0:  # paced: read the node's own status
                    statuses: list[float] = []
                    node.create_subscription(
                        SimulationStatus,
                        "/sim/status",
                        lambda m: statuses.append(m.real_time_factor),
                        10,
                    )
                    deadline = time.monotonic() + seconds + 1.5
                    while time.monotonic() < deadline:
                        executor.spin_once(timeout_sec=0.05)
                    return float(np.median(statuses[-int(seconds * 10) :]))
                client = node.create_client(StepSimulation, "/sim/step")
                wait_until(lambda: client.wait_for_service(timeout_sec=0.1), 30, "/sim/step")
                simulated, began = 0.0, time.monotonic()
                while time.monotonic() - began < seconds:
                    future = client.call_async(StepSimulation.Request(steps=step_batch))
                    executor.spin_until_future_complete(future, timeout_sec=60)
                    if future.result() is None or not future.result().success:
                        raise RuntimeError(f"/sim/step failed: {future.result()}")
                    simulated += step_batch * 0.001
                return simulated / (time.monotonic() - began)
            finally:
                executor.remove_node(node)
                node.destroy_node()
                context.try_shutdown()
                if responder is not None:
                    responder.terminate()
                    responder.wait(10)
                sim.stop()

    alone = run(["mode:=lockstep"], 1000, controller=False)
    rows.append(
        (
            "real-time factor, lockstep, the node stepped by /sim/step (1000 a call)",
            ">= 10x",
            f"{alone:.1f}x",
        )
    )
    free = run(["mode:=lockstep"], 1000, controller=True)
    rows.append(
        (
            "real-time factor, lockstep, + a controller answering every joint state",
            "-",
            f"{free:.1f}x",
        )
    )
    shake = run(["mode:=lockstep", "lockstep_command_timeout:=0.5"], 100, controller=True)
    rows.append(
        ("real-time factor, lockstep with a command handshake every step", "-", f"{shake:.1f}x")
    )
    paced = run([], 0, controller=True)
    rows.append(("real-time factor, paced mode (reported on /sim/status)", "1.0", f"{paced:.3f}"))


def render_figures(rows: list[tuple[str, str, str]], work: Path, runs: int) -> None:
    from tmkit.scene.compose import load_scene
    from tmkit.sim import SimOptions, Simulation, build_model
    from tmkit.sim.render import SceneRenderer

    model = build_model(load_scene([SCENE], load_meshes=False), SimOptions(cache_dir=work / "c"))
    qpos = Simulation(model).data.qpos.copy()
    for shadows in (False, True):
        renderer = SceneRenderer(model, shadows=shadows)
        try:
            renderer.render(qpos)  # the GL context and the meshes' buffers
            times = repeat(lambda r=renderer: r.render(qpos), runs)
        finally:
            renderer.close()
        label = "with shadows" if shadows else "no shadows"
        rows.append((f"render 640x480 ({label}, EGL on the CPU)", "-", fmt_time(times, "ms")))


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="shorter runs")
    parser.add_argument("--no-nodes", action="store_true", help="skip the figures with nodes")
    args = parser.parse_args(argv)
    runs, seconds = (2, 3.0) if args.quick else (3, 8.0)
    rows: list[tuple[str, str, str]] = []
    with tempfile.TemporaryDirectory(prefix="tmkit-bench-sim-") as tmp:
        work = Path(tmp)
        build_figures(rows, work, runs)
        step_figures(rows, work, seconds)
        render_figures(rows, work, 5 if args.quick else 10)
        if not args.no_nodes:
            node_figures(rows, work, seconds)
    width = max(len(r[0]) for r in rows)
    goal_width = max(len(r[1]) for r in rows)
    print(f"{'figure':<{width}} | {'goal':<{goal_width}} | measured")
    print(f"{'-' * width}-|-{'-' * goal_width}-|-{'-' * 30}")
    for figure, goal, measured in rows:
        print(f"{figure:<{width}} | {goal:<{goal_width}} | {measured}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
