"""The pieces of ``tmkit launch`` that need no ROS graph: the default graph path, the
domain id check, the terminal output, and signal handling."""

from __future__ import annotations

import io
import os
import signal
from pathlib import Path

import pytest

from tmkit.cli.launch_cmd import (
    MAX_DOMAIN_ID,
    TerminalReporter,
    check_domain_id,
    default_graph,
    stop_on_signals,
)
from tmkit.launch import EventKind, LaunchError, LaunchEvent
from tmkit.launch.output import Stream
from tmkit.launch.restart import ExitStatus


def test_the_default_graph_is_in_the_checkout_or_here(tmp_path: Path) -> None:
    assert default_graph({"TMKIT_ROOT": "/repo"}, tmp_path) == Path(
        "/repo/config/graphs/default.yaml"
    )
    assert default_graph({}, tmp_path) == tmp_path / "config" / "graphs" / "default.yaml"


def test_domain_ids_dds_can_use_pass() -> None:
    for good in ({}, {"ROS_DOMAIN_ID": ""}, {"ROS_DOMAIN_ID": "0"}, {"ROS_DOMAIN_ID": "232"}):
        check_domain_id(good)
    for bad in (str(MAX_DOMAIN_ID + 1), "-1", "x", "1.5"):
        with pytest.raises(LaunchError, match="cannot be used"):
            check_domain_id({"ROS_DOMAIN_ID": bad})


def test_terminal_output_prefixes_and_colours() -> None:
    out, err = io.StringIO(), io.StringIO()
    plain = TerminalReporter(out, err, ["scene"], colour=False)
    plain.output("scene", Stream.STDOUT, "hello")
    plain.output("scene", Stream.STDERR, "oops")
    plain.event(LaunchEvent(EventKind.EXITED, "scene", "died (exit code 1)"))
    plain.say("stopped")
    assert out.getvalue() == "[scene] hello\n"
    assert err.getvalue() == "[scene] oops\n[launch] scene: died (exit code 1)\n[launch] stopped\n"
    out, err = io.StringIO(), io.StringIO()
    coloured = TerminalReporter(out, err, ["scene"], colour=True)
    coloured.output("scene", Stream.STDOUT, "hello")
    coloured.event(LaunchEvent(EventKind.EXITED, "scene", "died", status=ExitStatus(code=1)))
    coloured.event(LaunchEvent(EventKind.EXITED, "scene", "stopped", status=ExitStatus(code=0)))
    assert out.getvalue().startswith("\033[") and "[scene]\033[0m hello" in out.getvalue()
    assert "\033[1;31mdied\033[0m" in err.getvalue()  # deaths in red
    assert ": stopped\n" in err.getvalue()  # clean exits not


def test_a_closed_output_does_not_raise() -> None:
    out = io.StringIO()
    out.close()
    TerminalReporter(out, out, ["a"], colour=False).output("a", Stream.STDOUT, "x")


def test_signals_ask_to_stop_while_the_block_runs() -> None:
    asked: list[str] = []
    before = signal.getsignal(signal.SIGHUP)
    with stop_on_signals(asked.append):
        os.kill(os.getpid(), signal.SIGHUP)
        os.kill(os.getpid(), signal.SIGTERM)
    assert asked == ["SIGHUP received", "SIGTERM received"]
    assert signal.getsignal(signal.SIGHUP) == before
