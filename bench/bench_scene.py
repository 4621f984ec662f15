"""Figures of the scene layer on Baxter + a table + 6 blocks (config/scenes/baxter).

    source scripts/env.sh && python bench/bench_scene.py [--quick]

Prints ``figure | goal | measured`` rows: parse time (URDF, scene files, SRDF pairs and
every mesh), compile time, compiled load time (frames are built on first use; also
shown: a load followed by building every frame), their ratio, FK of an arm chain, a full
collision check, a reparent (time and bytes newly allocated), and the resident memory
(PSS and RSS, from /proc/PID/smaps_rollup) of 4 processes that map one compiled scene
against 4 that parse it. Times are the median of repeated runs (the best in brackets);
the machine is shared, so expect noise.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
import timeit
import tracemalloc
from collections.abc import Callable
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SCENE = ROOT / "config" / "scenes" / "baxter" / "baxter-blocks.robray"
PROCESSES = 4


def repeat(fn: Callable[[], object], runs: int) -> tuple[float, float]:
    """(median, best) seconds of ``runs`` calls of ``fn``."""
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return statistics.median(times), min(times)


def per_call(fn: Callable[[], object], number: int, repeats: int = 5) -> tuple[float, float]:
    """(median, best) seconds per call over ``repeats`` batches of ``number`` calls."""
    batches = [t / number for t in timeit.repeat(fn, number=number, repeat=repeats)]
    return statistics.median(batches), min(batches)


def fmt_time(seconds: tuple[float, float], unit: str) -> str:
    scale = {"s": 1.0, "ms": 1e3, "us": 1e6}[unit]
    return f"{seconds[0] * scale:.3g} {unit} (best {seconds[1] * scale:.3g})"


CHILD = textwrap.dedent(
    """
    import sys, numpy as np
    from pathlib import Path

    def memory():
        fields = {}
        for line in Path("/proc/self/smaps_rollup").read_text().splitlines()[1:]:
            key, value = line.split(":", 1)
            fields[key] = int(value.split()[0])
        return fields["Pss"], fields["Rss"]

    mode, target = sys.argv[1], sys.argv[2]
    import tmkit.scene.graph  # the core both kinds of process use
    input()
    print(*memory(), flush=True)
    input()
    if mode == "mapped":
        from tmkit.scene.compiled import load_compiled
        graph = load_compiled(target)
    else:
        from tmkit.scene.compose import load_scene
        graph = load_scene([target])
    total = 0.0
    for frame in graph.frames():  # touch every mesh vertex, as a checker or renderer would
        for geometry in frame.geometry:
            data = getattr(geometry.shape, "data", None)
            if data is not None:
                total += float(np.asarray(data.vertices, dtype=np.float64).sum())
    print("loaded", flush=True)
    input()
    print(*memory(), flush=True)
    input()
    """
)


def memory_of_processes(mode: str, target: Path) -> tuple[float, float, float, float]:
    """(total PSS, total RSS, scene PSS per process, scene RSS per process), MiB, of
    PROCESSES processes alive together that each load the scene by ``mode``."""
    children = [
        subprocess.Popen(
            [sys.executable, "-c", CHILD, mode, str(target)],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        for _ in range(PROCESSES)
    ]

    def tell(line: str = "") -> None:
        for child in children:
            assert child.stdin is not None
            child.stdin.write(line + "\n")
            child.stdin.flush()

    def read() -> list[str]:
        return [child.stdout.readline().strip() for child in children if child.stdout]

    try:
        tell()
        before = [tuple(map(int, line.split())) for line in read()]
        tell()
        read()  # "loaded" from all: every process now holds the scene
        tell()
        after = [tuple(map(int, line.split())) for line in read()]
        tell()
    finally:
        for child in children:
            child.wait(timeout=60)
    kib = 1024.0
    pss = sum(a[0] for a in after) / kib
    rss = sum(a[1] for a in after) / kib
    scene_pss = statistics.mean(a[0] - b[0] for a, b in zip(after, before, strict=True)) / kib
    scene_rss = statistics.mean(a[1] - b[1] for a, b in zip(after, before, strict=True)) / kib
    return pss, rss, scene_pss, scene_rss


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="fewer repetitions")
    args = parser.parse_args()
    parses = 2 if args.quick else 4
    loads = 100 if args.quick else 400

    import logging

    logging.getLogger("trimesh").setLevel(logging.ERROR)
    from tmkit.scene.collision import CollisionChecker
    from tmkit.scene.compiled import load_compiled, write_compiled
    from tmkit.scene.compose import load_scene
    from tmkit.scene.kinematics import KinematicModel

    rows: list[tuple[str, str, str]] = []
    graph = load_scene([SCENE])  # warm-up: imports of yourdfpy, trimesh, lxml
    objects = len(graph.frames_of_type("moveable"))
    parse = repeat(lambda: load_scene([SCENE]), parses)
    rows.append((f"parse (URDF + table + {objects} objects, meshes)", "-", fmt_time(parse, "s")))
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "scene.tmks"
        compile_ = repeat(lambda: write_compiled(graph, path), 10)
        size = path.stat().st_size
        rows.append(("compile (encode + atomic write, after parse)", "-", fmt_time(compile_, "ms")))
        whole = (parse[0] + compile_[0], parse[1] + compile_[1])
        rows.append(("compile from sources (parse + write)", "-", fmt_time(whole, "s")))
        rows.append(("compiled file size", "-", f"{size / 2**20:.2f} MiB"))
        load = repeat(lambda: load_compiled(path), loads)
        rows.append(("compiled load (mmap, checksums, graph)", "<= 1 ms", fmt_time(load, "ms")))
        light = repeat(lambda: load_compiled(path, verify=False), loads)
        rows.append(("compiled load, tables checksum only", "-", fmt_time(light, "ms")))
        # a compiled scene's frames are built on first use: a consumer that touches every
        # frame and its geometry (kinematics, collision, rendering) pays this in total
        whole_load = repeat(lambda: [f.geometry for f in load_compiled(path).frames()], loads)
        rows.append(("compiled load, then every frame built", "-", fmt_time(whole_load, "ms")))
        rows.append(("ratio parse / compiled load", ">= 100x", f"{parse[0] / load[0]:.0f}x"))

        kinematics = KinematicModel(graph)
        chain = kinematics.chain("base", "right_gripper")
        q_chain = np.random.default_rng(0).uniform(chain.lower, chain.upper)
        fk = per_call(lambda: chain.fk(q_chain), 20000)
        rows.append(("FK of an arm chain (7 DOF, 4x4 result)", "<= 2 us", fmt_time(fk, "us")))
        fk_se3 = per_call(lambda: chain.fk_se3(q_chain), 20000)
        rows.append(("FK of an arm chain (SE3 result)", "-", fmt_time(fk_se3, "us")))
        jac = per_call(lambda: chain.jacobian(q_chain), 20000)
        rows.append(("Jacobian of an arm chain", "-", fmt_time(jac, "us")))

        from tmkit.scene.realtime import RealtimeKinematics

        view = RealtimeKinematics(graph)
        q_all = chain.full_vector(q_chain)
        every = per_call(lambda: view.update(q_all), 2000)
        rows.append((f"FK of all {len(graph)} frames (real-time view)", "-", fmt_time(every, "us")))
        tracemalloc.start()
        view.update(q_all)
        start = tracemalloc.get_traced_memory()[0]
        tracemalloc.reset_peak()
        for _ in range(100):
            view.update(q_all)
        current, peak = tracemalloc.get_traced_memory()
        tracemalloc.stop()
        rows.append(
            (
                "real-time FK: bytes allocated per call",
                "0",
                f"{(current - start) / 100:.0f} B kept, {peak - start} B transient (numpy)",
            )
        )

        checker = CollisionChecker(graph, kinematics)
        rng = np.random.default_rng(1)
        base = graph.variables.default()
        free = []
        while len(free) < 50:
            q = chain.full_vector(rng.uniform(chain.lower, chain.upper), base)
            if not checker.in_collision(q):
                free.append(q)
        check = per_call(lambda: [checker.in_collision(q) for q in free], 100)
        check = (check[0] / len(free), check[1] / len(free))
        rows.append(
            (
                f"full collision check ({checker.model.ngeoms} geometries, "
                f"{checker.pair_count} pairs)",
                "<= 30 us",
                fmt_time(check, "us"),
            )
        )
        q0 = graph.variables.default()
        graph.variables  # noqa: B018 - computed once; a reparent carries it over
        reparent = per_call(lambda: graph.reparent("block_a", "end_effector_grasp", q0), 2000)
        rows.append(("reparent (keeps the absolute pose)", "-", fmt_time(reparent, "us")))
        tracemalloc.start()
        start = tracemalloc.get_traced_memory()[0]
        moved = graph.reparent("block_a", "end_effector_grasp", q0)
        new_bytes = tracemalloc.get_traced_memory()[0] - start
        from tmkit.scene import SceneGraph

        start = tracemalloc.get_traced_memory()[0]
        rebuilt = SceneGraph.from_frames(moved.frames(), allowed=moved.allowed_collisions)
        full_bytes = tracemalloc.get_traced_memory()[0] - start
        tracemalloc.stop()
        del rebuilt
        rows.append(
            (
                "reparent: bytes newly allocated",
                "O(log n)",
                f"{new_bytes} B (a full copy of the graph's maps: {full_bytes} B)",
            )
        )
        rebuild = repeat(lambda: checker.for_graph(moved), 5)
        first = repeat(lambda: CollisionChecker(graph, kinematics), 3)
        rows.append(
            (
                "collision checker after a reparent (coal reused)",
                "cheap",
                f"{fmt_time(rebuild, 'ms')} vs {fmt_time(first, 'ms')} new",
            )
        )

        mapped = memory_of_processes("mapped", path)
        parsed = memory_of_processes("parsed", SCENE)
        for label, (pss, rss, scene_pss, scene_rss) in (
            ("map one compiled scene", mapped),
            ("parse the scene", parsed),
        ):
            rows.append(
                (
                    f"memory of {PROCESSES} processes that {label}",
                    "mapped < parsed",
                    f"PSS {pss:.0f} MiB, RSS {rss:.0f} MiB; the scene adds "
                    f"PSS {scene_pss:.1f} / RSS {scene_rss:.1f} MiB per process",
                )
            )

    width = max(len(r[0]) for r in rows)
    goal_width = max(len(r[1]) for r in rows)
    print(f"{'figure':<{width}} | {'goal':<{goal_width}} | measured")
    print(f"{'-' * width}-|-{'-' * goal_width}-|-{'-' * 30}")
    for figure, goal, measured in rows:
        print(f"{figure:<{width}} | {goal:<{goal_width}} | {measured}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
