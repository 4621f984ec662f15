"""Topic selection by whole-name regular expressions."""

from __future__ import annotations

import pytest

from tmkit.bag.errors import BagError
from tmkit.bag.topics import TopicFilter


def test_everything_by_default_and_exclude_wins() -> None:
    assert TopicFilter().accepts("/anything")
    f = TopicFilter(include=("/tf.*", "/joint_states"), exclude=("/tf_static",))
    assert f.accepts("/tf") and f.accepts("/joint_states")
    assert not f.accepts("/tf_static")
    assert not f.accepts("/joint_states_extra")  # whole names only
    assert not f.accepts("/x/tf")


def test_empty_patterns_are_ignored() -> None:
    f = TopicFilter(include=("",), exclude=("",))
    assert f.include == () and f.exclude == ()
    assert f.accepts("/rosout")


def test_bad_pattern_names_the_parameter() -> None:
    with pytest.raises(BagError, match=r"parameter exclude: '/tf\(' is not a regular expression"):
        TopicFilter(exclude=("/tf(",))
