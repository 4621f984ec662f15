"""The recorder loses nothing: 1 kHz /joint_states (17 joints) plus /tf for 60 s.

    source scripts/env.sh && python bench/bench_recorder.py [--seconds 60] [--depth 0]

Starts the recorder node and a real publisher process (test/support/bag_source.py) on
a private ROS domain, publishes for ``--seconds``, stops the recorder with SIGINT and
prints, per topic, how many messages were published and how many the file holds, then
the recorder's CPU share while recording (fraction of one core, sampled from the
kernel's accounting), its peak resident memory, the time to close the file, and the
file's size, chunks and compression ratio. Exits 1 when anything was lost that the
recorder did not report lost, or the file is not complete.

The publisher keeps every message until the recorder acknowledges it (``--depth 0``),
so a loss is the recorder's; with ``--depth 100`` (a usual robot publisher) what the
publisher dropped undelivered is also printed as the recorder reported it
(``reported_lost``).
"""

from __future__ import annotations

import argparse
import json
import re
import signal
import sys
import tempfile
import time
from pathlib import Path

import psutil

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "test"))

from support.bag_runs import (  # noqa: E402 (after the sys.path line)
    log_of,
    messages_by_topic,
    start_recorder,
    start_source,
    wait_for_counts,
    wait_for_log,
)
from support.ros import exclusive_domain, ros_env  # noqa: E402 (after the sys.path line)

from tmkit.bag import (  # noqa: E402 (after the sys.path line)
    BagWriter,
    MessageDefinition,
    TopicSpec,
    WriterOptions,
    open_recording,
)


def _cpu_s(process: psutil.Process) -> float:
    times = process.cpu_times()
    return float(times.user + times.system)


def writer_throughput(work: Path, count: int = 50_000, size: int = 700) -> float:
    """Messages per second the writer alone sustains (zstd chunks), for ``size``-byte
    messages (a 17-joint JointState is about 700 B)."""
    writer = BagWriter.create(work / "throughput.mcap", WriterOptions())
    channel = writer.add_topic(
        TopicSpec("/joint_states", MessageDefinition("sensor_msgs/msg/JointState", "ros2msg", ""))
    )
    data = bytes(range(256)) * (size // 256) + bytes(size % 256)
    start = time.perf_counter()
    for i in range(count):
        writer.write(channel, i, i, data, time.monotonic_ns())
    writer.close()
    return count / (time.perf_counter() - start)


def run(seconds: float, rate: float, tf_rate: float, depth: int, work: Path) -> dict[str, object]:
    """Record one run; the figures as a dict (printed by :func:`main`)."""
    with exclusive_domain() as domain:
        env = ros_env(domain)
        output = work / "bench.mcap"
        recorder = start_recorder(env, work, output)
        source = None
        try:
            wait_for_log(recorder, r"recording to ", 60)
            counts_file = work / "counts.json"
            source = start_source(
                env,
                work,
                counts_file,
                seconds,
                [
                    "--wait-for-subscribers",
                    *("--rate", str(rate), "--tf-rate", str(tf_rate), "--depth", str(depth)),
                ],
            )
            wait_for_log(source, r"bag_source: publishing", 60)
            watched = psutil.Process(recorder.popen.pid)
            cpu0, wall0 = _cpu_s(watched), time.monotonic()
            peak_rss = 0
            while not counts_file.exists():
                peak_rss = max(peak_rss, watched.memory_info().rss)
                if not source.alive():
                    raise RuntimeError(f"the source died:\n{log_of(source)}")
                time.sleep(0.5)
            cpu1, wall1 = _cpu_s(watched), time.monotonic()
            published = wait_for_counts(counts_file, source, 30)
            closing = time.monotonic()
            status = recorder.stop(signal.SIGINT, timeout=60)
            close_s = time.monotonic() - closing
        finally:
            if source is not None:
                source.stop()
            recorder.stop()
        if status != 0:
            raise RuntimeError(f"the recorder exited with {status}:\n{log_of(recorder)}")
        recording = open_recording(output)
        topics = messages_by_topic(output)
        recorded = {topic: len(topics.get(topic, [])) for topic in published}
        raw = sum(len(m.data) for messages in topics.values() for m in messages)
        reported = re.search(r"; (\d+) lost before reaching it", log_of(recorder))
        return {
            "seconds": seconds,
            "published": published,
            "recorded": recorded,
            "lost": sum(published.values()) - sum(recorded.values()),
            "reported_lost": int(reported.group(1)) if reported else 0,
            "publisher_depth": depth,
            "recorder_cpu_share": (cpu1 - cpu0) / (wall1 - wall0),
            "recorder_peak_rss_mib": peak_rss / 2**20,
            "close_s": close_s,
            "file_mib": recording.file_bytes / 2**20,
            "chunks": len(recording.chunks),
            "compression_ratio": raw / max(1, recording.file_bytes),
            "complete": recording.complete,
        }


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=60.0, help="publishing time, s")
    parser.add_argument("--rate", type=float, default=1000.0, help="/joint_states rate, Hz")
    parser.add_argument("--tf-rate", type=float, default=1000.0, help="/tf rate, Hz")
    parser.add_argument(
        "--depth", type=int, default=0, help="the publisher's history; 0 keeps all (default)"
    )
    parser.add_argument("--json", type=Path, help="also write the figures to this file")
    args = parser.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="bench_recorder_") as work:
        figures = run(args.seconds, args.rate, args.tf_rate, args.depth, Path(work))
        figures["writer_messages_per_s"] = writer_throughput(Path(work))
    published = figures["published"]
    recorded = figures["recorded"]
    print(
        f"recorder: {args.seconds:g} s of /joint_states at {args.rate:g} Hz, "
        f"/tf at {args.tf_rate:g} Hz, publisher history "
        + (f"{args.depth}" if args.depth else "keep all")
    )
    print(f"{'topic':<22}{'published':>12}{'recorded':>12}")
    for topic in sorted(published):
        print(f"{topic:<22}{published[topic]:>12}{recorded[topic]:>12}")
    print(
        f"lost messages:           {figures['lost']} "
        f"(reported lost by the recorder: {figures['reported_lost']})"
    )
    print(f"recorder CPU share:      {figures['recorder_cpu_share']:.1%} of one core")
    print(f"recorder peak RSS:       {figures['recorder_peak_rss_mib']:.0f} MiB")
    print(f"close (summary) time:    {figures['close_s']:.2f} s")
    print(
        f"file:                    {figures['file_mib']:.1f} MiB, {figures['chunks']} chunks, "
        f"compression {figures['compression_ratio']:.1f}x, complete: {figures['complete']}"
    )
    print(
        f"writer alone:            {figures['writer_messages_per_s']:.0f} messages/s (700 B, zstd)"
    )
    if args.json:
        args.json.write_text(json.dumps(figures, indent=2, sort_keys=True))
    # A loss the recorder reported is the publisher's (only possible with --depth N).
    unexplained = figures["lost"] != figures["reported_lost"]
    return 0 if not unexplained and figures["complete"] else 1


if __name__ == "__main__":
    sys.exit(main())
