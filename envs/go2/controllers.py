"""The trot controller a :class:`~envs.go2.controller_config.ControllerConfig` names.

``backend: reference`` is :class:`envs.go2.locomotion.TrotController`; ``backend: compiled``
is :class:`envs.go2.compiled_controller.CompiledTrotController` (imported only then: numba
and its cached kernels load at its construction).
"""

from __future__ import annotations

from envs.go2.controller_config import ControllerConfig
from envs.go2.locomotion import TrotController
from envs.go2.robot import Go2Robot


def make_controller(robot: Go2Robot, config: ControllerConfig = ControllerConfig()) -> TrotController:
    """The trot controller ``config.backend`` names, driving ``robot``."""
    if config.backend == "compiled":
        from envs.go2.compiled_controller import CompiledTrotController

        return CompiledTrotController(robot, config=config)
    return TrotController(robot, config=config)
