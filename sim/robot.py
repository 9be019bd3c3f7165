"""The robot's body and camera: one source of truth for its size, speeds and image size."""
from __future__ import annotations

ROBOT_RADIUS = 0.25        # m, a cylinder
ROBOT_HEIGHT = 1.0         # m
CAMERA_HEIGHT = 0.9        # m above the floor
IMAGE_WIDTH = 160          # px, the paper's input size
IMAGE_HEIGHT = 120         # px
FOV_DEG = 75.0             # default horizontal field of view (deg); the vertical one follows from 4:3
CONTROL_DT = 0.1           # s, one control period: velocities are held this long
MAX_VX = 1.0               # m/s forward
MAX_VY = 0.5               # m/s sideways (holonomic base)
MAX_OMEGA = 1.5            # rad/s
