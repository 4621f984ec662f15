"""Fixed-seed problem generators: blocksworld, logistics, Towers of Hanoi, the grid
blocksworld and delivery, as PDDL problem text for the domains in ``config/domains``.

The same arguments always give the same text (``random.Random(seed)``), so benchmarks and
property tests are reproducible. Blocksworld states are random sets of towers: each
block, in a shuffled order, starts a new tower or goes on top of an existing one with
equal chance.
"""

from __future__ import annotations

import itertools
import random

from tmkit.task.errors import TaskError


def _towers(blocks: list[str], rng: random.Random) -> list[list[str]]:
    order = list(blocks)
    rng.shuffle(order)
    towers: list[list[str]] = []
    for block in order:
        choice = rng.randrange(len(towers) + 1)
        if choice == len(towers):
            towers.append([block])
        else:
            towers[choice].append(block)
    return towers


def _check(value: int, low: int, what: str) -> None:
    if value < low:
        raise TaskError(f"{what} must be at least {low}, got {value}")


def blocksworld(blocks: int, seed: int) -> str:
    """A random blocksworld problem (domain ``blocksworld``): random towers to random towers."""
    _check(blocks, 1, "the number of blocks")
    rng = random.Random(seed)
    names = [f"b{i}" for i in range(1, blocks + 1)]
    start, goal = _towers(names, rng), _towers(names, rng)
    init = ["(handempty)"]
    for tower in start:
        init.append(f"(ontable {tower[0]})")
        init.extend(f"(on {upper} {lower})" for lower, upper in itertools.pairwise(tower))
        init.append(f"(clear {tower[-1]})")
    goals = [f"(on {upper} {lower})" for t in goal for lower, upper in itertools.pairwise(t)]
    if not goals:  # all on the table: ask for that instead of an empty goal
        goals = [f"(ontable {b})" for b in names]
    return (
        f"(define (problem blocks-{blocks}-{seed})\n  (:domain blocksworld)\n"
        f"  (:objects {' '.join(names)} - block)\n"
        f"  (:init {' '.join(init)})\n"
        f"  (:goal (and {' '.join(goals)})))\n"
    )


def grid_blocksworld(blocks: int, seed: int, size: int = 7, surface: str = "front_table") -> str:
    """A random TMKit-style grid problem (domain ``grid-blocksworld``): random towers at
    random cells of a ``size`` × ``size`` grid, to random towers."""
    _check(blocks, 1, "the number of blocks")
    _check(size, 1, "the grid size")
    rng = random.Random(seed)
    half = size // 2
    cells = [
        f"{surface}__{i}__{j}" for i in range(-half, size - half) for j in range(-half, size - half)
    ]
    names = [f"block_{chr(ord('a') + i)}" if blocks <= 26 else f"block_{i}" for i in range(blocks)]
    start, goal = _towers(names, rng), _towers(names, rng)
    if len(start) > len(cells):
        raise TaskError(f"{len(start)} towers do not fit on {len(cells)} cells")
    bases = rng.sample(cells, len(start))
    init = ["(HANDEMPTY)"]
    used = set(bases)
    for base, tower in zip(bases, start, strict=True):
        init.append(f"(= (POSITION {tower[0]}) {base})")
        init.extend(f"(= (POSITION {upper}) {lower})" for lower, upper in itertools.pairwise(tower))
        init.append(f"(CLEAR {tower[-1]})")
    init.extend(f"(CLEAR {c})" for c in cells if c not in used)
    goals = [f"(= (POSITION {u}) {lo})" for t in goal for lo, u in itertools.pairwise(t)]
    if not goals:
        goals = [f"(not (= (POSITION {start[0][0]}) {bases[0]}))"] if len(start[0]) else []
    return (
        f"(define (problem grid-{blocks}-{seed})\n  (:domain grid-blocksworld)\n"
        f"  (:objects {' '.join(names)} - BLOCK {' '.join(cells)} - LOCATION)\n"
        f"  (:init {' '.join(init)})\n"
        f"  (:goal (and {' '.join(goals)})))\n"
    )


def hanoi(discs: int) -> str:
    """Towers of Hanoi with ``discs`` discs (d1 the smallest), from peg1 to peg3."""
    _check(discs, 1, "the number of discs")
    pegs = ["peg1", "peg2", "peg3"]
    names = [f"d{i}" for i in range(1, discs + 1)]
    init = [f"(smaller {p} {d})" for p in pegs for d in names]
    init += [f"(smaller {names[j]} {names[i]})" for i in range(discs) for j in range(i + 1, discs)]
    init += ["(clear peg2)", "(clear peg3)", "(clear d1)", f"(on {names[-1]} peg1)"]
    init += [f"(on {names[i]} {names[i + 1]})" for i in range(discs - 1)]
    goal = [f"(on {names[-1]} peg3)"] + [
        f"(on {names[i]} {names[i + 1]})" for i in range(discs - 1)
    ]
    return (
        f"(define (problem hanoi-{discs})\n  (:domain hanoi)\n"
        f"  (:objects {' '.join(pegs + names)})\n"
        f"  (:init {' '.join(init)})\n"
        f"  (:goal (and {' '.join(goal)})))\n"
    )


def logistics(
    cities: int, packages: int, seed: int, locations_per_city: int = 2, airplanes: int = 1
) -> str:
    """A random logistics problem (domain ``logistics``): one truck and one airport per
    city, packages at random places going to random other places."""
    _check(cities, 1, "the number of cities")
    _check(packages, 1, "the number of packages")
    _check(locations_per_city, 1, "the number of locations per city")
    rng = random.Random(seed)
    objects: list[str] = []
    init: list[str] = []
    places: list[str] = []
    for c in range(1, cities + 1):
        objects.append(f"city{c} - city")
        city_places = [f"apt{c}"] + [f"loc{c}-{k}" for k in range(1, locations_per_city)]
        for place in city_places:
            kind = "airport" if place.startswith("apt") else "location"
            objects.append(f"{place} - {kind}")
            init.append(f"(in-city {place} city{c})")
        places.extend(city_places)
        objects.append(f"truck{c} - truck")
        init.append(f"(at truck{c} {rng.choice(city_places)})")
    airports = [f"apt{c}" for c in range(1, cities + 1)]
    for a in range(1, airplanes + 1):
        objects.append(f"plane{a} - airplane")
        init.append(f"(at plane{a} {rng.choice(airports)})")
    goals: list[str] = []
    for p in range(1, packages + 1):
        objects.append(f"pkg{p} - package")
        start = rng.choice(places)
        goal = rng.choice([q for q in places if q != start] or [start])
        init.append(f"(at pkg{p} {start})")
        goals.append(f"(at pkg{p} {goal})")
    return (
        f"(define (problem logistics-{cities}-{packages}-{seed})\n  (:domain logistics)\n"
        f"  (:objects {' '.join(objects)})\n"
        f"  (:init {' '.join(init)})\n"
        f"  (:goal (and {' '.join(goals)})))\n"
    )


def delivery(packages: int, seed: int, trucks: int = 2) -> str:
    """A random delivery problem (domain ``delivery``) on a ring of six places around the hub."""
    _check(packages, 1, "the number of packages")
    _check(trucks, 1, "the number of trucks")
    rng = random.Random(seed)
    ring = ["north", "east", "south", "west", "depot", "yard"]
    roads = []
    for a, b in zip(["hub", *ring], [*ring, "hub"], strict=True):
        roads += [f"(road {a} {b})", f"(road {b} {a})"]
    places = ["hub", *ring]
    init = list(roads)
    names = [f"t{i}" for i in range(1, trucks + 1)]
    init += [f"(= (truck-at {t}) {rng.choice(places)})" for t in names]
    packs = [f"p{i}" for i in range(1, packages + 1)]
    for p in packs:
        start = rng.choice(places)
        init.append(f"(= (package-at {p}) {start})")
        init.append(f"(destination {p} {rng.choice([q for q in places if q != start])})")
    return (
        f"(define (problem delivery-{packages}-{seed})\n  (:domain delivery)\n"
        f"  (:objects {' '.join(ring)} - place {' '.join(names)} - truck "
        f"{' '.join(packs)} - package)\n"
        f"  (:init {' '.join(init)})\n"
        f"  (:goal (forall (?p - package) (delivered ?p))))\n"
    )
