"""Offscreen images (EGL on the CPU): the overview camera sees the robot and the table,
an image changes where an object moves, bad requests name what is wrong."""

from __future__ import annotations

import numpy as np
import pytest
from support.sim_scenes import GANTRY_GAINS, gantry_scene

from tmkit.sim import SimError, SimModel, SimOptions, Simulation, build_model
from tmkit.sim.options import parse_gains
from tmkit.sim.render import SceneRenderer, check_request


@pytest.fixture(scope="module")
def gantry(tmp_path_factory: pytest.TempPathFactory) -> SimModel:
    graph = gantry_scene(tmp_path_factory.mktemp("gantry"))
    options = SimOptions(
        cache_dir=tmp_path_factory.mktemp("cache"), gains=parse_gains(GANTRY_GAINS)
    )
    return build_model(graph, options)


@pytest.fixture(scope="module")
def renderer(gantry: SimModel) -> SceneRenderer:
    r = SceneRenderer(gantry)
    yield r
    r.close()


def test_overview_image_shows_the_scene(gantry: SimModel, renderer: SceneRenderer) -> None:
    sim = Simulation(gantry)
    image = renderer.render(sim.data.qpos)
    assert image.shape == (480, 640, 3) and image.dtype == np.uint8
    red = (image[..., 0] > 150) & (image[..., 1] < 80) & (image[..., 2] < 80)
    assert red.sum() > 20  # the red block is in view
    # the table top (grey) fills a good part of the middle of the picture
    assert image.std() > 10


def test_moving_an_object_changes_the_image_there(
    gantry: SimModel, renderer: SceneRenderer
) -> None:
    sim = Simulation(gantry)
    before = renderer.render(sim.data.qpos, width=320, height=240)
    qpos = np.array(sim.data.qpos)
    block = next(o for o in gantry.tables.objects if o.name == "block_a")
    qpos[block.qpos + 2] += 0.3  # lift the red block 30 cm
    after = renderer.render(qpos, width=320, height=240)
    assert before.shape == (240, 320, 3)
    changed = np.abs(after.astype(int) - before.astype(int)).sum(axis=2) > 30
    assert 20 < changed.sum() < 0.2 * changed.size


def test_bad_requests_name_what_is_wrong(gantry: SimModel, renderer: SceneRenderer) -> None:
    assert check_request(gantry, "", 0, 0) == ("overview", 640, 480)
    with pytest.raises(SimError, match="unknown camera 'side'") as error:
        check_request(gantry, "side", 0, 0)
    assert "overview" in str(error.value)
    with pytest.raises(SimError, match="image size 5000×10 is out of range"):
        check_request(gantry, "", 5000, 10)
    with pytest.raises(SimError, match="a snapshot of 3 positions"):
        renderer.render(np.zeros(3))


def test_shadows_can_be_drawn(gantry: SimModel) -> None:
    sim = Simulation(gantry)
    shadowed = SceneRenderer(gantry, shadows=True)
    try:
        plain = SceneRenderer(gantry, shadows=False)
        try:
            a = shadowed.render(sim.data.qpos, width=160, height=120)
            b = plain.render(sim.data.qpos, width=160, height=120)
        finally:
            plain.close()
    finally:
        shadowed.close()
    assert np.abs(a.astype(int) - b.astype(int)).mean() > 1.0  # the shadow pass drew
