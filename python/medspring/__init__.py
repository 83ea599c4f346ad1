"""medspring: real-time soft-tissue models from CT, for surgical simulators and trainers.

Each pipeline stage is a function on files that returns, as plain Python values, what the
command-line tool writes as JSON:

    phantom, segment, medial, build, tune, simulate, validate, render, pipeline

and the simulation is a class with numpy arrays (n x 3, millimetres, LPS) and forces in
newtons:

    tissue = medspring.Tissue("hybrid.json")
    jaws = tissue.grasp(at_mm=(10, -40, 5), radius_mm=4)
    tissue.move_tool(jaws, (10, -45, 5))
    tissue.step(100)
    tissue.positions(), tissue.tool_force(jaws)

RealtimeLoop steps a tissue's model at a fixed rate on its own thread; set_pose() drives its
forceps from a Python thread through the virtual coupling.

Bad input raises medspring.InputError (a ValueError) with the command-line tool's message; a
step that cannot be saved raises medspring.SimulationError (a RuntimeError).
"""

from ._medspring import (  # noqa: F401
    InputError,
    RealtimeLoop,
    SimulationError,
    Tissue,
    __version__,
    build,
    medial,
    phantom,
    pipeline,
    render,
    segment,
    simulate,
    tune,
    validate,
)

__all__ = [
    "InputError",
    "RealtimeLoop",
    "SimulationError",
    "Tissue",
    "__version__",
    "build",
    "medial",
    "phantom",
    "pipeline",
    "render",
    "segment",
    "simulate",
    "tune",
    "validate",
]
