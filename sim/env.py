"""Gymnasium environment: the robot in a generated office building, seeing through its camera.

``reset(seed=s)`` builds the building of seed ``s`` (the world is reused while the seed stays the same)
and puts the robot at a random free pose in a random office, drawn from the env's ``np_random``.
Reward is 0: the env is a simulator for experts, data generation and execution, not an RL task; tasks
wrap it and define their own reward.  ``terminated`` is always False; ``truncated`` becomes True after
``max_steps`` steps.  ``info`` holds ground truth for labels and scorers only: ``collided``, ``pose``,
``place_type`` (office / corridor / hall), ``seed``.
"""
from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from agent.errors import BehavenavError
from sim.floorplan import generate
from sim.robot import IMAGE_HEIGHT, IMAGE_WIDTH, MAX_OMEGA, MAX_VX, MAX_VY, ROBOT_RADIUS
from sim.world import DEFAULT_FOV_DEG, World

VMAX_X = MAX_VX   # m/s forward/backward
VMAX_Y = MAX_VY   # m/s sideways
WMAX = MAX_OMEGA  # rad/s


class BehaveNavEnv(gym.Env):
    """Observation: (120, 160, 3) uint8 RGB, or (120, 160, 1) uint8 gray with ``gray=True``.
    Action: robot-frame velocities (vx, vy, omega) within (VMAX_X, VMAX_Y, WMAX)."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 10}

    def __init__(self, offices: int = 16, fov_deg: float = DEFAULT_FOV_DEG, max_steps: int = 500,
                 gray: bool = False, control_dt: float = 0.1, render_mode: str | None = None) -> None:
        if isinstance(max_steps, bool) or not isinstance(max_steps, int) or max_steps < 1:
            raise BehavenavError(f"max_steps must be a whole number >= 1, got {max_steps!r}")
        if render_mode not in (None, "rgb_array"):
            raise BehavenavError(f"render_mode must be None or 'rgb_array', got {render_mode!r}")
        generate(0, offices)   # validates ``offices`` with the floor plan's own message
        self.offices, self.fov_deg, self.max_steps, self.gray = offices, fov_deg, max_steps, bool(gray)
        self.control_dt, self.render_mode = control_dt, render_mode
        shape = (IMAGE_HEIGHT, IMAGE_WIDTH, 1) if self.gray else (IMAGE_HEIGHT, IMAGE_WIDTH, 3)
        self.observation_space = spaces.Box(0, 255, shape=shape, dtype=np.uint8)
        high = np.array([VMAX_X, VMAX_Y, WMAX], dtype=np.float32)
        self.action_space = spaces.Box(-high, high, dtype=np.float32)
        self.world: World | None = None
        self._seed: int | None = None
        self._steps = 0
        # validate fov/control_dt now, not at the first reset
        World(generate(0, 1), fov_deg=fov_deg, control_dt=control_dt).close()

    def _observe(self) -> np.ndarray:
        if self.gray:
            return self.world.camera_gray()[:, :, None]
        return self.world.camera()

    def _info(self, collided: bool) -> dict:
        x, y, yaw = self.world.pose()
        return {"collided": collided, "pose": (x, y, yaw), "place_type": self.world.plan.place_type_at(x, y),
                "seed": self._seed}

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        building = seed if seed is not None else (self._seed if self._seed is not None
                                                  else int(self.np_random.integers(2 ** 31)))
        if self.world is None or building != self._seed:
            if self.world is not None:
                self.world.close()
            self.world = World(generate(int(building), self.offices), fov_deg=self.fov_deg,
                               control_dt=self.control_dt)
            self._seed = int(building)
        plan, rng = self.world.plan, self.np_random
        for _ in range(1000):
            office = plan.offices[int(rng.integers(len(plan.offices)))]
            r = office.rect
            m = ROBOT_RADIUS + 0.1
            x, y = rng.uniform(r.x0 + m, r.x1 - m), rng.uniform(r.y0 + m, r.y1 - m)
            if self.world.is_free(x, y):
                break
        else:  # cannot happen with 3 m x 4 m offices; say so if it ever does
            raise BehavenavError(f"no free pose found in the offices of building {building}")
        self.world.reset_robot(float(x), float(y), float(rng.uniform(-math.pi, math.pi)))
        self._steps = 0
        return self._observe(), self._info(False)

    def step(self, action):
        if self.world is None:
            raise BehavenavError("call reset() before step()")
        a = np.clip(np.asarray(action, dtype=np.float64).reshape(3), self.action_space.low, self.action_space.high)
        result = self.world.step(float(a[0]), float(a[1]), float(a[2]))
        self._steps += 1
        return self._observe(), 0.0, False, self._steps >= self.max_steps, self._info(result.collided)

    def render(self):
        if self.render_mode == "rgb_array" and self.world is not None:
            return self.world.camera()
        return None

    def close(self) -> None:
        if self.world is not None:
            self.world.close()
            self.world = None


if "BehaveNav-v0" not in gym.registry:
    gym.register(id="BehaveNav-v0", entry_point="sim.env:BehaveNavEnv")
