"""itasc: constraint-based robot task specification with estimation of geometric uncertainty.

The Python face of the C++ library (iTaSC, De Schutter et al.): load a task file, step its
Controller from your own loop, run the simulator of the paper, read estimates and logs as NumPy
arrays.

Units are SI (m, s, rad; joint velocities rad/s or m/s). The world frame w is the robot's base
link. Arrays in are 1-D float64 (or a dtype NumPy casts to float64 safely); arrays out are new
float64 arrays (copies), except the columns of a Log, which are read-only views of its data.
Errors in task files, URDF and options raise ConfigError (a ValueError) with the message of the
command line, ``<file>:<line>: <key>: <what>``.

    >>> import itasc
    >>> task = itasc.load_task("examples/fig3_plane_barrel.yaml")
    >>> log = itasc.Simulator(task, seed=7).run()       # the same as `itasc run --seed 7`
    >>> log["est"][-1], log.names("est")
"""

from ._core import (
    ConfigError,
    Controller,
    CycleStatus,
    Estimate,
    Robot,
    Simulator,
    Task,
    batch,
    load_task,
    task_from_yaml,
)
from ._log import Log

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "Controller",
    "CycleStatus",
    "Estimate",
    "Log",
    "Robot",
    "Simulator",
    "Task",
    "batch",
    "load_task",
    "task_from_yaml",
]
