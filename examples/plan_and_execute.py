"""Plan with the planner node and execute the plan with the control node, as any ROS 2
program would: two action clients, nothing from tmkit.

Start the graph first (``tmkit launch`` or ``ros2 launch launch/graph.launch.py``, in a
shell with ``source scripts/env.sh``), then::

    python examples/plan_and_execute.py --domain sussman
    python examples/plan_and_execute.py --domain blocks --problem blocks-4 --plan-only

It prints the planner's feedback (phase, horizon, task plans tried, operator being
refined), the plan's statistics, then the execution's feedback (step k of N and the
tracking error), and exits 0 on success, 1 with the server's error code and message
otherwise, 2 when no server answers.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

import rclpy
from rclpy.action import ActionClient
from rclpy.node import Node

from tmkit_interfaces.action import Execute, Plan


def _wait(node: Node, future: Any, timeout: float) -> Any:
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    if not future.done():
        raise TimeoutError(f"no answer within {timeout:g} s")
    return future.result()


def _run_goal(node: Node, client: ActionClient, goal: Any, timeout: float, feedback: Any) -> Any:
    name = client._action_name  # for the messages only
    if not client.wait_for_server(timeout_sec=10.0):
        raise ConnectionError(f"no action server {name} (is the graph running?)")
    handle = _wait(node, client.send_goal_async(goal, feedback_callback=feedback), 10.0)
    if not handle.accepted:
        raise RuntimeError(f"{name} rejected the goal")
    try:
        return _wait(node, handle.get_result_async(), timeout).result
    except KeyboardInterrupt:
        _wait(node, handle.cancel_goal_async(), 5.0)
        raise


def plan(node: Node, args: argparse.Namespace) -> Any:
    client = ActionClient(node, Plan, "/planner/plan")
    goal = Plan.Goal(domain=args.domain, problem=args.problem, seed=args.seed)
    goal.goal_facts = list(args.goal_fact)

    def feedback(message: Any) -> None:
        f = message.feedback
        print(
            f"  plan: {f.phase_name:6s} horizon {f.horizon:2d}  task plans {f.task_plans:3d}  "
            f"refined {f.operators_refined:3d} (failed {f.operators_failed})  "
            f"{f.current_action}",
            flush=True,
        )

    result = _run_goal(node, client, goal, args.timeout, feedback)
    if result.error_code != Plan.Result.SUCCESS:
        print(f"planning failed ({result.error_code}): {result.error_message}", file=sys.stderr)
        return None
    s = result.statistics
    print(
        f"plan: {len(result.plan.steps)} steps, {s.task_plans} task plans tried, "
        f"{s.total_time:.2f} s (task {s.task_time:.2f} s, motion {s.motion_time:.2f} s)"
    )
    print(result.plan_text)
    return result.plan


def execute(node: Node, plan_msg: Any, timeout: float) -> bool:
    client = ActionClient(node, Execute, "/control/execute")

    def feedback(message: Any) -> None:
        f = message.feedback
        print(
            f"  execute: step {f.step + 1}/{f.step_count} {f.action:28s} "
            f"tracking {f.tracking_error * 1000:6.2f} mrad  {f.segment_progress:4.0%}",
            flush=True,
        )

    result = _run_goal(node, client, Execute.Goal(plan=plan_msg), timeout, feedback)
    if result.error_code != Execute.Result.SUCCESSFUL:
        print(f"execution failed ({result.error_code}): {result.error_string}", file=sys.stderr)
        return False
    print(
        f"executed {result.steps_completed} steps in {result.duration:.1f} s, largest "
        f"tracking error {result.max_tracking_error * 1000:.2f} mrad"
    )
    return True


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--domain", default="sussman", help="a registered domain")
    parser.add_argument("--problem", default="", help="its problem (default: the domain's)")
    parser.add_argument("--goal-fact", action="append", default=[], help="extra goal fact")
    parser.add_argument("--seed", type=int, default=0, help="motion planner seed (0: default)")
    parser.add_argument("--timeout", type=float, default=600.0, help="per action, s")
    parser.add_argument("--plan-only", action="store_true", help="do not execute the plan")
    args = parser.parse_args(argv)
    rclpy.init()
    node = Node("tmkit_example_client")
    try:
        plan_msg = plan(node, args)
        if plan_msg is None:
            return 1
        if args.plan_only:
            return 0
        return 0 if execute(node, plan_msg, args.timeout) else 1
    except (ConnectionError, TimeoutError, RuntimeError) as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        return 130
    finally:
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    sys.exit(main())
