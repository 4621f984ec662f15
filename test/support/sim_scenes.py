"""Scenes and helpers for the simulation tests: a small gantry robot, the Baxter scene,
and inverse kinematics to put a Baxter gripper where a test needs it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from tmkit.scene import SceneGraph
from tmkit.scene.compose import load_scene
from tmkit.scene.transforms import inverse

REPO_ROOT = Path(__file__).resolve().parents[2]
BAXTER_SCENE = REPO_ROOT / "config" / "scenes" / "baxter" / "baxter-blocks.robray"

#: A gantry: a carriage sliding along x above a table, a lift moving a hand up and down
#: (prismatic joints), a fixed grasp frame under the hand, and two blocks on the table.
GANTRY = """
def block 0.05;
frame gantry { translation [0, 0, 1.0];
    geometry { shape box; dimension [1.2, 0.1, 0.05]; } }
frame carriage { parent gantry; type prismatic; axis [1, 0, 0]; limits [-0.5, 0.5];
    geometry { shape box; dimension [0.08, 0.08, 0.04]; } }
frame lift { parent carriage; type prismatic; axis [0, 0, 1]; limits [-0.6, 0.0];
    translation [0, 0, -0.1];
    geometry { shape box; dimension [0.04, 0.04, 0.1]; } }
frame hand { parent lift; translation [0, 0, -0.05]; }
frame grasp { parent hand; translation [0, 0, -0.025]; }
frame table { translation [0, 0, 0.4];
    geometry { shape box; dimension [1.0, 0.6, 0.02]; isa surface; } }
frame block_a { parent table; translation [0.1, 0, (block + 0.02) / 2];
    geometry { shape box; dimension [block, block, block]; isa moveable; color [1, 0, 0]; } }
frame block_b { parent table; translation [-0.2, 0.1, (block + 0.02) / 2];
    geometry { shape cylinder; height block; radius 0.02; isa moveable; } }
allow_collision gantry carriage;  // the carriage runs inside the beam
frame cone_marker { parent table; translation [0.4, 0.25, 0.01];
    geometry { shape cone; height 0.05; start_radius 0.02; end_radius 0; collision 0; } }
"""

#: A pose of the Baxter's arms above the table, grippers down (rad).
UNTUCKED = {
    "right_s1": -0.55,
    "right_e1": 0.75,
    "right_w1": 1.26,
    "left_s1": -0.55,
    "left_e1": 0.75,
    "left_w1": 1.26,
}

#: Gains for the gantry's prismatic joints (N/m, N·s/m).
GANTRY_GAINS = ("* 4000 60",)


def gantry_scene(directory: Path) -> SceneGraph:
    path = directory / "gantry.robray"
    path.write_text(GANTRY)
    return load_scene([path], load_meshes=False)


def baxter_scene() -> SceneGraph:
    return load_scene([BAXTER_SCENE], load_meshes=False)


def baxter_ik(
    graph: SceneGraph, tip: str, T_world_target: np.ndarray, q0: np.ndarray
) -> np.ndarray:
    """A full configuration vector with ``tip`` at ``T_world_target`` (damped least
    squares on the arm's 7 joints from ``q0``; raises when it does not converge)."""
    import pinocchio as pin

    from tmkit.scene.kinematics import KinematicModel

    chain = KinematicModel(graph).chain("base", tip, graph.variables.configuration(q0))
    indices = [graph.variables.index[v] for v in chain.variables]
    x = np.array(q0)[indices]
    for _ in range(500):
        T = chain.fk(x)
        error_p = T_world_target[:3, 3] - T[:3, 3]
        error_r = pin.log3(T_world_target[:3, :3] @ T[:3, :3].T)
        error = np.concatenate([error_p, error_r])
        if np.linalg.norm(error) < 1e-7:
            full = np.array(q0)
            full[indices] = x
            return full
        J = chain.jacobian(x)
        step = J.T @ np.linalg.solve(J @ J.T + 1e-4 * np.eye(6), error)
        x = np.clip(x + step, chain.lower, chain.upper)
    raise RuntimeError(f"IK for {tip} did not converge (error {np.linalg.norm(error):.2e})")


def relative(T_a: np.ndarray, T_b: np.ndarray) -> np.ndarray:
    return inverse(T_a) @ T_b
