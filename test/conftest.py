"""Shared fixtures: an isolated ROS domain per test, and real node processes."""

from __future__ import annotations

import sys
from collections.abc import Iterator
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))

from support.ros import NodeProcess, exclusive_domain, ros_env


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption(
        "--run-slow", action="store_true", help="also run the long (slow) variants of tests"
    )


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    if config.getoption("--run-slow"):
        return
    skip = pytest.mark.skip(reason="long variant: run with --run-slow (or make bench)")
    for item in items:
        if "slow" in item.keywords:
            item.add_marker(skip)


@pytest.fixture
def ros_domain(monkeypatch: pytest.MonkeyPatch) -> Iterator[int]:
    """A ROS domain id held exclusively by this test; set in this process's environment."""
    with exclusive_domain() as domain:
        for key, value in ros_env(domain).items():
            monkeypatch.setenv(key, value)
        yield domain


@pytest.fixture
def node_env(ros_domain: int) -> dict[str, str]:
    """The environment for node processes of this test (its own domain)."""
    return ros_env(ros_domain)


@pytest.fixture
def processes(tmp_path: Path) -> Iterator[list[NodeProcess]]:
    """Processes appended here are stopped (SIGINT, then harder) after the test."""
    started: list[NodeProcess] = []
    yield started
    for process in reversed(started):
        process.stop()


@pytest.fixture
def rclpy_context(ros_domain: int) -> Iterator[object]:
    """An initialized rclpy context on the test's domain, shut down afterwards."""
    import rclpy
    from rclpy.context import Context

    context = Context()
    rclpy.init(context=context, domain_id=ros_domain)
    try:
        yield context
    finally:
        context.try_shutdown()
