"""Scenes of the blocksworld demo on the Baxter: N = 3 ... 8 blocks on the front table,
in random towers at the start and in other random towers at the goal, on cells the
right hand reaches. The same seed gives the same scenes (the files are checked in).

    python config/domains/blocks/generate_scenes.py          # (re)write the scene files
    python config/domains/blocks/generate_scenes.py --check  # exit 1 if any file differs

Cells are those of the semantics (0.1 m apart, cell (0, 0) at the table's centre);
towers are at most three blocks high.
"""

from __future__ import annotations

import argparse
import os
import random
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).resolve().parent
CELLS = [(i, j) for i in (-3, -2, -1) for j in range(-4, 1)] + [(0, j) for j in range(-4, 0)]
MAX_HEIGHT = 3
COLOURS = [
    (0.8, 0.1, 0.1), (0.1, 0.6, 0.1), (0.1, 0.2, 0.8), (0.9, 0.8, 0.1),
    (0.8, 0.4, 0.1), (0.6, 0.1, 0.7), (0.1, 0.7, 0.7), (0.5, 0.5, 0.5),
]
SIZES = range(3, 9)


def towers(names: list[str], rng: random.Random) -> list[list[str]]:
    """The blocks in random order cut into towers of 1 ... MAX_HEIGHT blocks."""
    order = names[:]
    rng.shuffle(order)
    out: list[list[str]] = []
    while order:
        height = rng.randint(1, min(MAX_HEIGHT, len(order)))
        out.append(order[:height])
        order = order[height:]
    return out


def scene_text(title: str, layout: list[list[str]], cells: list[tuple[int, int]]) -> str:
    lines = [
        f"/* {title} (written by generate_scenes.py: do not edit). */",
        'include "../../scenes/baxter/baxter.robray";',
        'include "../../scenes/baxter/block-class.robray";',
        "",
    ]
    for tower, (i, j) in zip(layout, cells, strict=True):
        below = None
        for name in tower:
            r, g, b = COLOURS[ord(name[-1]) - ord("a")]
            if below is None:
                where = f"parent front_table;\n    translation [{i / 10:g}, {j / 10:g}, on_table];"
            else:
                where = f"parent {below};\n    translation [0, 0, block_size];"
            lines.append(f"frame {name} {{\n    {where}")
            lines.append(f"    geometry {{ isa block; color [{r:g}, {g:g}, {b:g}]; }}\n}}")
            below = name
    return "\n".join(lines) + "\n"


def scenes(n: int, seed: int) -> tuple[str, str]:
    """The start and goal scene files of ``n`` blocks."""
    rng = random.Random(seed)
    names = [f"block_{chr(ord('a') + k)}" for k in range(n)]
    start, goal = towers(names, rng), towers(names, rng)
    title = f"Blocksworld on the Baxter, {n} blocks, seed {seed}"
    return (
        scene_text(f"{title}: the start", start, rng.sample(CELLS, len(start))),
        scene_text(f"{title}: the goal", goal, rng.sample(CELLS, len(goal))),
    )


def files() -> dict[Path, str]:
    out: dict[Path, str] = {}
    for n in SIZES:
        start, goal = scenes(n, seed=n)
        out[HERE / f"blocks-{n}-start.robray"] = start
        out[HERE / f"blocks-{n}-goal.robray"] = goal
    return out


def write_atomically(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as handle:
            handle.write(text)
        os.replace(tmp, path)
    except OSError:
        Path(tmp).unlink(missing_ok=True)
        raise


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--check", action="store_true", help="only check the files")
    args = parser.parse_args(argv)
    stale = [p for p, text in files().items() if not p.exists() or p.read_text() != text]
    if args.check:
        for path in stale:
            print(f"{path.name} differs from what the generator writes", file=sys.stderr)
        return 1 if stale else 0
    for path in stale:
        write_atomically(path, files()[path])
    return 0


if __name__ == "__main__":
    sys.exit(main())
