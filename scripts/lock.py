"""Write requirements.lock: exact pins of every wheel installed in the venv.

Only real distributions (``*.dist-info``) are pinned: the ROS wheels also ship
``*.egg-info`` records of their inner packages (``rclpy``, ``action_msgs``...),
which are not installable from an index and must not appear in the lock.
"""

from __future__ import annotations

import importlib.metadata as md
import sys
from pathlib import Path

SKIP = {"tmkit", "pip"}


def main() -> int:
    pins: dict[str, str] = {}
    for dist in md.distributions():
        path = getattr(dist, "_path", None)
        if path is None or not str(path).endswith(".dist-info"):
            continue
        name = dist.metadata["Name"]
        if name is None or name.lower() in SKIP:
            continue
        pins[name.lower()] = f"{name}=={dist.version}"
    out = Path(sys.argv[1] if len(sys.argv) > 1 else "requirements.lock")
    lines = [
        "# Exact pins for every Python dependency (regenerate with: make lock).",
        "# Installed with: pip install --no-deps -r requirements.lock",
        *sorted(pins.values(), key=str.lower),
    ]
    out.write_text("\n".join(lines) + "\n")
    print(f"wrote {len(pins)} pins to {out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
