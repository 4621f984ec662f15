"""The client of the split-graph test, in a process of its own: it waits for the planner
across the link, plans the Sussman ``c-aside`` problem there and executes the plan here,
printing ``FIGURE`` lines and, last, ``SPLIT OK`` (or the failure, with exit status 1).

Why a process: the client's discovery settings (range, static peers, UDP only) must be
the ones it starts with. In the pytest process, after any other test that made a DDS
participant there, a client with these settings never discovered the planner over the
link (reproduced after ``test_load``'s five clients; alone it did). Fast DDS keeps state
per process (its participant factory, and what it read from the environment when first
used); the transports alone are not the cause: with ``FASTDDS_BUILTIN_TRANSPORTS=UDPv4``
for the whole pytest run it still failed. In a fresh process it passes either way.

    python -m support.split_client DOMAIN_ID   (from test/, with the link's environment)
"""

from __future__ import annotations

import sys
import time


def main(domain_id: int) -> int:
    import rclpy
    from rclpy.context import Context

    from support.graph_rig import GraphClient
    from tmkit_interfaces.action import Execute, Plan

    context = Context()
    rclpy.init(context=context, domain_id=domain_id)
    client = GraphClient(context, "split_client")
    try:
        client.spin_until(client.plan.server_is_ready, 240.0, "the planner over the link")
        began = time.monotonic()
        outcome = client.watched(
            client.plan,
            Plan.Goal(domain="sussman", problem="c-aside"),
            "/planner/plan",
            silence=15.0,
        ).wait(600.0)
        if not outcome.ok:
            print(f"SPLIT FAILED planning: {outcome.lost}", flush=True)
            return 1
        result = outcome.result
        if result.error_code != 0:
            print(f"SPLIT FAILED planning: {result.error_message}", flush=True)
            return 1
        print(f"FIGURE plan over the link: {time.monotonic() - began:.1f} s", flush=True)
        began = time.monotonic()
        outcome = client.watched(
            client.execute, Execute.Goal(plan=result.plan), "/control/execute"
        ).wait(600.0)
        if not outcome.ok or outcome.result.error_code != 0:
            why = outcome.lost if not outcome.ok else outcome.result.error_string
            print(f"SPLIT FAILED executing: {why}", flush=True)
            return 1
        print(f"FIGURE execution of that plan here: {time.monotonic() - began:.1f} s", flush=True)
        print("SPLIT OK", flush=True)
        return 0
    except TimeoutError as error:
        print(f"SPLIT FAILED: {error}", flush=True)
        return 1
    finally:
        client.close()
        context.try_shutdown()


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1])))
