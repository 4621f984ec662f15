"""The simulation layer: the scene as a MuJoCo model, stepped, commanded and observed.

Importing this package is cheap: MuJoCo is imported when a model is first built.

The main entry points::

    from tmkit.scene import load_scene
    from tmkit.sim import SimOptions, build_model, Simulation

    graph = load_scene(["config/scenes/baxter/baxter-blocks.robray"], load_meshes=False)
    model = build_model(graph, SimOptions())           # -> SimModel (MjModel + name tables)
    sim = Simulation(model)                            # holds the start configuration
    sim.set_targets(sim.targets_of({"right_s0": 0.3})) # position servo targets, rad / m
    sim.step(1000)                                     # 1 s at the 1 ms step
    sim.read_joints(positions, velocities, efforts)    # into preallocated arrays
    sim.grasp("block_a", "end_effector_grasp")         # weld at the current relative pose
    sim.release("block_a")

Conventions are the scene layer's (:mod:`tmkit.scene`): transforms ``T_a_b`` are 4×4
float64 arrays mapping frame ``b`` coordinates to frame ``a``; quaternions are
``(x, y, z, w)``; SI units. Poses are in the scene's global root frame.
"""

from tmkit.sim.errors import SimError
from tmkit.sim.model import SimModel, build_model
from tmkit.sim.options import ServoGain, SimOptions
from tmkit.sim.simulation import Simulation

__all__ = ["ServoGain", "SimError", "SimModel", "SimOptions", "Simulation", "build_model"]
