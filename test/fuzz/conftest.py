"""The workspace every fuzz test writes its inputs into: a private copy of config/."""

from __future__ import annotations

from collections.abc import Iterator

import pytest

from fuzz.harness import Workspace


@pytest.fixture(scope="session")
def workspace() -> Iterator[Workspace]:
    space = Workspace()
    yield space
    space.close()
