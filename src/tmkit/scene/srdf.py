"""Import the allowed collisions of an SRDF file (``<disable_collisions>``).

Each ``<disable_collisions link1="A" link2="B" .../>`` becomes an allowed pair of the
frames named like the links (URDF links keep their names as frames). Everything else in
the SRDF (groups, states, end effectors) is not part of a scene and is skipped.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

from tmkit.errors import SourceLocation
from tmkit.scene.errors import SceneError, location_on_line


@dataclass(frozen=True)
class AllowedPair:
    """Two frames whose contact is ignored, and where each name was written."""

    frame_a: str
    frame_b: str
    location_a: SourceLocation | None = None
    location_b: SourceLocation | None = None


def import_srdf(path: Path, display_name: str | None = None) -> tuple[AllowedPair, ...]:
    """The ``disable_collisions`` pairs of the SRDF file ``path``, in file order."""
    from lxml import etree  # type: ignore[import-untyped]

    name = display_name or str(path)
    try:
        content = path.read_bytes()
    except OSError as error:
        raise SceneError(
            f"cannot read SRDF {name}: {error.strerror}", expected="a readable SRDF file"
        ) from None
    text = content.decode("utf-8", errors="replace")
    try:
        root = etree.fromstring(content, parser=etree.XMLParser(remove_comments=True))
    except etree.XMLSyntaxError as error:
        line, column = error.position if error.position else (1, 1)
        raise SceneError(
            f"malformed XML: {error.msg}",
            location=location_on_line(name, text, line, column=column),
            expected="well-formed SRDF XML",
        ) from None
    if root.tag != "robot":
        raise SceneError(
            f"the document is a <{root.tag}>, not an SRDF <robot>",
            location=location_on_line(name, text, root.sourceline or 1, f"<{root.tag}"),
            expected="<robot>",
        )
    pairs: list[AllowedPair] = []
    for element in root.iter("disable_collisions"):
        line = element.sourceline or 1
        names = []
        for attribute in ("link1", "link2"):
            value = element.get(attribute)
            if not value:
                raise SceneError(
                    f"<disable_collisions> has no '{attribute}'",
                    location=location_on_line(name, text, line, "<disable_collisions"),
                    expected='link1="A" link2="B"',
                )
            where = location_on_line(name, text, line, f'"{value}"', after=f"{attribute}=")
            names.append((value, where))
        (a, location_a), (b, location_b) = names
        pairs.append(AllowedPair(a, b, location_a, location_b))
    return tuple(pairs)
