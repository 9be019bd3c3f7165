"""A PyBullet scene built from a FloorPlan, a cylindrical robot and its first-person camera.

Design choices, and why:

* **Rendering** uses pybullet's TinyRenderer (CPU, no display).  Its cost grows with the number of bodies
  and the pixels that triangles cover, so all walls sharing a texture are merged into *one* mesh body
  (N_WALL_TEXTURES bodies in all), floor and ceiling are one quad each, and every landmark picture is a
  single textured quad body (one body each, so that segmentation masks tell which picture is in view).
  TinyRenderer culls back faces, so each wall contributes its two faces and the end caps you can see.
* **Motion** is :func:`sim.kinematics.integrate`: exact disc-versus-wall-box geometry in substeps of at
  most 5 cm (so the robot never tunnels through a wall at any speed), sliding along a wall on contact
  and reporting ``collided``.  The expert is planned and checked with the same function, so expert data
  recorded here and motion during evaluation follow one rule.
* The camera sits at the robot's centre, CAMERA_HEIGHT above the floor, looking along the heading.  The
  robot's own cylinder is invisible to it: seen from inside, all its faces are back faces.
* ``fov_deg`` is the *horizontal* field of view (how camera specs are usually written); the vertical one
  follows from the 4:3 image.
"""
from __future__ import annotations

import math
import os
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from sim._pybullet import p

from agent.errors import BehavenavError
from sim.png import save_png
from sim.floorplan import CELL, LANDMARK_POOL, N_WALL_TEXTURES, WALL_HEIGHT, WALL_THICKNESS, FloorPlan
from sim import kinematics
from sim.landmark_designs import design_image
from sim.robot import CAMERA_HEIGHT, CONTROL_DT, FOV_DEG, IMAGE_HEIGHT, IMAGE_WIDTH, ROBOT_HEIGHT, ROBOT_RADIUS
from sim.textures import (CEILING_TEXTURE_METRES, FLOOR_TEXTURE_METRES, WALL_TEXTURE_METRES, ceiling_texture,
                          floor_texture, texture_file, wall_texture)

# The eye sits this far ahead of the robot's centre.  Not for realism: TinyRenderer drops triangles, or
# spins for seconds, when a vertex lies exactly in the plane through the eye across the view direction
# (depth 0, division by zero).  Geometry is on a 0.05 m grid and graph poses are "round", so an offset
# that is no multiple of 0.05 m keeps such exact coincidences away.
CAMERA_FORWARD = 0.0137
DEFAULT_FOV_DEG = FOV_DEG        # horizontal
NEAR_M = 0.05                    # < the closest a wall face can get to the camera (ROBOT_RADIUS)
FAR_M = 60.0                     # beyond this nothing is drawn (white); costs little, see benchmarks/render_fps.py
FLAT_TILE_M = 4.0                # floor/ceiling tile size (render speed, see _flat_mesh)
WALL_PIECE_M = 2.5               # long wall faces are drawn in pieces at most this long (render speed)
PICTURE_FRAME_PX = 4             # dark frame drawn round each landmark picture (of 64 px)
LIGHT = dict(lightDirection=[0.4, 0.7, 1.0], lightColor=[1.0, 1.0, 1.0], lightDistance=10.0,
             lightAmbientCoeff=0.72, lightDiffuseCoeff=0.42, lightSpecularCoeff=0.0, shadow=0)


def check_gui_available() -> None:
    """pybullet's GUI prints X11 noise and exits the whole process without a screen: refuse clearly."""
    if sys.platform.startswith("linux") and not os.environ.get("DISPLAY"):
        raise BehavenavError("--gui needs a screen, but DISPLAY is not set; run without --gui "
                             "(headless rendering works everywhere)")


@dataclass(frozen=True)
class StepResult:
    """Outcome of one control period: whether a wall stopped the robot, and the pose it ended in."""
    collided: bool
    pose: tuple[float, float, float]


def wall_boxes(plan: FloorPlan) -> np.ndarray:
    """Solid wall boxes as rows (xmin, xmax, ymin, ymax), the very boxes that motion collides with
    (:func:`sim.kinematics.wall_boxes`), so what is drawn is what stops the robot."""
    return kinematics.wall_boxes(plan)[:, [0, 2, 1, 3]]


class _Mesh:
    """Vertices, UVs, normals and triangle indices of one merged, textured mesh."""

    def __init__(self) -> None:
        self.v: list[list[float]] = []
        self.uv: list[list[float]] = []
        self.n: list[list[float]] = []
        self.i: list[int] = []

    def quad(self, corners, uvs, normal) -> None:
        """Corners counter-clockwise as seen from the side ``normal`` points to (the visible side)."""
        k = len(self.v)
        self.v += [list(map(float, c)) for c in corners]
        self.uv += [list(map(float, t)) for t in uvs]
        self.n += [list(map(float, normal))] * 4
        self.i += [k, k + 1, k + 2, k, k + 2, k + 3]

    def vertical_quad(self, a, b, z0: float, z1: float, u_a: float, u_b: float, normal) -> None:
        """Wall face from floor point ``a`` to ``b`` (a->b must run along z x normal), in pieces no longer
        than WALL_PIECE_M."""
        v0, v1 = z0 / WALL_HEIGHT, z1 / WALL_HEIGHT
        n = max(1, math.ceil(math.dist(a, b) / WALL_PIECE_M - 1e-9))
        for k in range(n):
            t0, t1 = k / n, (k + 1) / n
            pa = (a[0] + (b[0] - a[0]) * t0, a[1] + (b[1] - a[1]) * t0)
            pb = (a[0] + (b[0] - a[0]) * t1, a[1] + (b[1] - a[1]) * t1)
            ua, ub = u_a + (u_b - u_a) * t0, u_a + (u_b - u_a) * t1
            self.quad([(pa[0], pa[1], z0), (pb[0], pb[1], z0), (pb[0], pb[1], z1), (pa[0], pa[1], z1)],
                      [(ua, v0), (ub, v0), (ub, v1), (ua, v1)], normal)


def _wall_meshes(plan: FloorPlan, boxes: np.ndarray, tops: bool) -> dict[int, _Mesh]:
    """One mesh per wall texture.  u is the world coordinate along the wall (shifted positive, since the
    renderer wraps UVs with modf), so neighbouring walls' textures line up."""
    ox, oy = plan.bounds.x0 - WALL_TEXTURE_METRES, plan.bounds.y0 - WALL_TEXTURE_METRES
    m = WALL_TEXTURE_METRES
    meshes: dict[int, _Mesh] = {}
    H = WALL_HEIGHT
    for w, (x0, x1, y0, y1) in zip(plan.walls, boxes):
        mesh = meshes.setdefault(w.texture, _Mesh())
        ux0, ux1, uy0, uy1 = (x0 - ox) / m, (x1 - ox) / m, (y0 - oy) / m, (y1 - oy) / m
        # four faces, each wound so that its outward normal side sees it
        mesh.vertical_quad((x0, y0), (x1, y0), 0, H, ux0, ux1, (0, -1, 0))    # south face
        mesh.vertical_quad((x1, y1), (x0, y1), 0, H, ux1, ux0, (0, 1, 0))     # north face
        mesh.vertical_quad((x1, y0), (x1, y1), 0, H, uy0, uy1, (1, 0, 0))     # east face
        mesh.vertical_quad((x0, y1), (x0, y0), 0, H, uy1, uy0, (-1, 0, 0))    # west face
        if tops:
            mesh.quad([(x0, y0, H), (x1, y0, H), (x1, y1, H), (x0, y1, H)],
                      [(ux0, 0.02), (ux1, 0.02), (ux1, 0.03), (ux0, 0.03)], (0, 0, 1))
    return meshes


def _flat_mesh(plan: FloorPlan, z: float, metres: float, up: bool, tile: float = FLAT_TILE_M) -> _Mesh:
    """Floor (``up``) or ceiling as square tiles over the parts of the building that are not solid.
    Small tiles render much faster than one huge quad in TinyRenderer (large triangles that cross the
    camera plane are expensive), and tiles over solid ground are never seen, so they are left out."""
    b, grid = plan.bounds, plan.grid
    k = max(1, int(round(tile / CELL)))
    mesh = _Mesh()
    for i in range(0, grid.shape[0], k):
        for j in range(0, grid.shape[1], k):
            if not grid[i:i + k, j:j + k].any():
                continue
            x0, y0 = plan.origin[0] + i * CELL, plan.origin[1] + j * CELL
            x1, y1 = min(x0 + k * CELL, b.x1), min(y0 + k * CELL, b.y1)
            corners = [(x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)]
            uvs = [((cx - b.x0) / metres, (cy - b.y0) / metres) for cx, cy, _ in corners]
            if up:
                mesh.quad(corners, uvs, (0, 0, 1))
            else:
                mesh.quad(corners[::-1], uvs[::-1], (0, 0, -1))
    return mesh


def picture_image(design: int, px: int = 64) -> np.ndarray:
    """A landmark design as hung on the wall: inside a dark frame that sets it apart from the wall."""
    img = design_image(design, px).copy()
    f = max(1, PICTURE_FRAME_PX * px // 64)
    img[:f], img[-f:], img[:, :f], img[:, -f:] = 30, 30, 30, 30
    return img


def _number(value, name: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)) or not math.isfinite(value):
        raise BehavenavError(f"{name} must be a finite number, got {value!r}")
    return float(value)


def _size(value, name: str) -> int:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or not 16 <= value <= 4096:
        raise BehavenavError(f"{name} must be a whole number of pixels from 16 to 4096, got {value!r}")
    return int(value)


class World:
    """A building, a robot and its camera, in a private pybullet client (several may coexist)."""

    def __init__(self, plan: FloorPlan, gui: bool = False, fov_deg: float = DEFAULT_FOV_DEG,
                 control_dt: float = CONTROL_DT, width: int = IMAGE_WIDTH, height: int = IMAGE_HEIGHT,
                 far: float = FAR_M) -> None:
        if not isinstance(plan, FloorPlan):
            raise BehavenavError(f"World needs a FloorPlan (from sim.floorplan.generate), got {type(plan).__name__}")
        fov = _number(fov_deg, "fov_deg")
        if not 10.0 <= fov <= 170.0:
            raise BehavenavError(f"fov_deg (horizontal field of view) must be between 10 and 170 degrees, got {fov_deg!r}")
        dt = _number(control_dt, "control_dt")
        if not 0 < dt <= 10:
            raise BehavenavError(f"control_dt must be a positive number of seconds (at most 10), got {control_dt!r}")
        far = _number(far, "far")
        if far <= 1.0:
            raise BehavenavError(f"far (camera range in metres) must be more than 1, got {far!r}")
        self.plan, self.fov_deg, self.control_dt, self.gui = plan, fov, dt, bool(gui)
        self.width, self.height = _size(width, "width"), _size(height, "height")
        self._boxes = wall_boxes(plan)
        self._client = -1
        if gui:
            check_gui_available()
        self._client = p.connect(p.GUI if gui else p.DIRECT)
        if self._client < 0:
            raise BehavenavError("could not start pybullet" + (" with a GUI (is a display available? only one GUI per process)" if gui else ""))
        try:
            self._build()
        except Exception:
            self.close()
            raise
        aspect = self.width / self.height
        vfov = math.degrees(2 * math.atan(math.tan(math.radians(fov) / 2) / aspect))
        self._projection = p.computeProjectionMatrixFOV(vfov, aspect, NEAR_M, far, physicsClientId=self._client)
        self._pose = (0.0, 0.0, 0.0)
        start = next(iter(self._free_office_centres()), None)
        if start is not None:
            self.reset_robot(*start, 0.0)

    # ---------------------------------------------------------------- scene
    def _texture(self, name: str, image: np.ndarray) -> int:
        return p.loadTexture(str(texture_file(name, image)), physicsClientId=self._client)

    def _mesh_body(self, mesh: _Mesh, texture: int, rgba=(1, 1, 1, 1)) -> int:
        c = self._client
        vs = p.createVisualShape(p.GEOM_MESH, vertices=mesh.v, indices=mesh.i, uvs=mesh.uv, normals=mesh.n,
                                 rgbaColor=list(rgba), physicsClientId=c)
        body = p.createMultiBody(baseMass=0, baseVisualShapeIndex=vs, physicsClientId=c)
        p.changeVisualShape(body, -1, textureUniqueId=texture, physicsClientId=c)
        return body

    def _build(self) -> None:
        c, plan = self._client, self.plan
        if self.gui:
            p.configureDebugVisualizer(p.COV_ENABLE_GUI, 0, physicsClientId=c)
        self.wall_bodies: dict[int, int] = {}
        for tex, mesh in sorted(_wall_meshes(plan, self._boxes, tops=self.gui).items()):
            self.wall_bodies[tex] = self._mesh_body(mesh, self._texture(f"wall{tex}", wall_texture(tex)))
        self.floor_body = self._mesh_body(_flat_mesh(plan, 0.0, FLOOR_TEXTURE_METRES, up=True),
                                          self._texture("floor", floor_texture()))
        self.ceiling_body = None
        if not self.gui:   # with a GUI you want to look in from above
            self.ceiling_body = self._mesh_body(_flat_mesh(plan, WALL_HEIGHT, CEILING_TEXTURE_METRES, up=False),
                                                self._texture("ceiling", ceiling_texture()))
        # one picture quad in its own frame: facing +x, centred on the origin
        half = 0.5
        quad = _Mesh()
        quad.quad([(0, -half, -half), (0, half, -half), (0, half, half), (0, -half, half)],
                  [(0, 0), (1, 0), (1, 1), (0, 1)], (1, 0, 0))
        self.landmark_bodies: dict[int, int] = {}    # landmark id -> body
        for lm in plan.landmarks:
            if not 0 <= lm.design < LANDMARK_POOL:
                raise BehavenavError(f"landmark {lm.id} has design {lm.design}, outside 0..{LANDMARK_POOL - 1}")
            vs = p.createVisualShape(p.GEOM_MESH, vertices=[[0, y * lm.size, z * lm.size] for _, y, z in quad.v],
                                     indices=quad.i, uvs=quad.uv, normals=quad.n, physicsClientId=c)
            yaw = math.atan2(lm.normal[1], lm.normal[0])
            body = p.createMultiBody(baseMass=0, baseVisualShapeIndex=vs, basePosition=[lm.x, lm.y, lm.z],
                                     baseOrientation=p.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=c)
            p.changeVisualShape(body, -1, textureUniqueId=self._texture(f"picture{lm.design}", picture_image(lm.design)),
                                physicsClientId=c)
            self.landmark_bodies[lm.id] = body
        col = p.createCollisionShape(p.GEOM_CYLINDER, radius=ROBOT_RADIUS, height=ROBOT_HEIGHT, physicsClientId=c)
        vis = p.createVisualShape(p.GEOM_CYLINDER, radius=ROBOT_RADIUS, length=ROBOT_HEIGHT,
                                  rgbaColor=[0.9, 0.4, 0.1, 1], physicsClientId=c)
        self.robot_body = p.createMultiBody(baseMass=0, baseCollisionShapeIndex=col, baseVisualShapeIndex=vis,
                                            basePosition=[0, 0, ROBOT_HEIGHT / 2], physicsClientId=c)

    def _free_office_centres(self):
        for o in self.plan.offices:
            x, y = o.rect.center
            if self.is_free(x, y):
                yield x, y

    # ---------------------------------------------------------------- motion
    def clearance(self, x: float, y: float) -> float:
        """Distance from (x, y) to the nearest wall surface (0 inside a wall)."""
        return float(kinematics.clearance(self.plan, np.array([[x, y]], dtype=float))[0])

    def is_free(self, x: float, y: float) -> bool:
        """Whether the robot's disc fits at (x, y) without touching a wall."""
        return kinematics.disc_free(self.plan, x, y)

    def reset_robot(self, x: float, y: float, yaw: float) -> None:
        """Put the robot at (x, y) facing ``yaw`` (rad); the spot must be free."""
        x, y, yaw = _number(x, "x"), _number(y, "y"), _number(yaw, "yaw")
        if not self.is_free(x, y):
            raise BehavenavError(f"cannot place the robot at ({x:.2f}, {y:.2f}): it would touch a wall "
                                 f"(needs {ROBOT_RADIUS} m clearance, has {self.clearance(x, y):.2f} m)")
        self._set_pose(x, y, yaw)

    def _set_pose(self, x: float, y: float, yaw: float) -> None:
        yaw = (yaw + math.pi) % (2 * math.pi) - math.pi
        self._pose = (x, y, yaw)
        p.resetBasePositionAndOrientation(self.robot_body, [x, y, ROBOT_HEIGHT / 2],
                                          p.getQuaternionFromEuler([0, 0, yaw]), physicsClientId=self._client)

    def pose(self) -> tuple[float, float, float]:
        """(x, y, yaw) of the robot; yaw in (-pi, pi]."""
        return self._pose

    def step(self, vx: float, vy: float, omega: float) -> StepResult:
        """Move for one control period at robot-frame velocities (vx forward, vy left, in m/s; omega in
        rad/s, counter-clockwise).  Motion is :func:`sim.kinematics.integrate`, the same rule the expert
        is planned and checked with: walls stop or slide the robot, never let it through."""
        vx, vy, omega = _number(vx, "vx"), _number(vy, "vy"), _number(omega, "omega")
        pose, collided = kinematics.integrate(self.plan, self._pose, (vx, vy, omega), self.control_dt)
        self._set_pose(*pose)
        return StepResult(collided, self._pose)

    # ---------------------------------------------------------------- camera
    def _view(self, pose=None):
        x, y, yaw = self._pose if pose is None else pose
        c, s = math.cos(yaw), math.sin(yaw)
        eye = [x + CAMERA_FORWARD * c, y + CAMERA_FORWARD * s, CAMERA_HEIGHT]
        target = [eye[0] + c, eye[1] + s, CAMERA_HEIGHT]
        return p.computeViewMatrix(eye, target, [0, 0, 1], physicsClientId=self._client)

    def _render(self, flags: int, pose=None):
        _, _, rgba, _, seg = p.getCameraImage(self.width, self.height, self._view(pose), self._projection,
                                              renderer=p.ER_TINY_RENDERER, flags=flags,
                                              physicsClientId=self._client, **LIGHT)
        return np.asarray(rgba, dtype=np.uint8).reshape(self.height, self.width, 4), seg

    def render(self) -> tuple[np.ndarray, np.ndarray]:
        """RGB (H, W, 3) and segmentation mask (H, W; body id per pixel, -1 for none) of ONE render:
        what label makers need, at the cost of one frame.  Ground truth: never for the executor."""
        rgba, seg = self._render(0)
        return (np.ascontiguousarray(rgba[:, :, :3]),
                np.asarray(seg, dtype=np.int32).reshape(self.height, self.width))

    def camera(self, rgb: bool = True) -> np.ndarray:
        """First-person image: (H, W, 3) uint8 RGB, or (H, W) uint8 gray with ``rgb=False``."""
        img = np.ascontiguousarray(self._render(p.ER_NO_SEGMENTATION_MASK)[0][:, :, :3])
        return img if rgb else _gray(img)

    def camera_gray(self) -> np.ndarray:
        """First-person image as (H, W) uint8 gray."""
        return self.camera(rgb=False)

    def visible_landmarks(self, min_pixels: int = 1) -> dict[int, int]:
        """Landmark id -> number of its pixels in the current camera image (ground truth for labels and
        tests, from pybullet's segmentation mask; never for the agent's decisions)."""
        _, seg = self._render(0)
        seg = np.asarray(seg).reshape(self.height, self.width)
        ids, counts = np.unique(seg, return_counts=True)
        by_body = {b: lid for lid, b in self.landmark_bodies.items()}
        return {by_body[int(b)]: int(n) for b, n in zip(ids, counts) if int(b) in by_body and n >= min_pixels}

    def set_landmarks_visible(self, visible: bool) -> None:
        """Show or hide every picture (e.g. to render a building without its landmarks)."""
        for body in self.landmark_bodies.values():
            p.changeVisualShape(body, -1, rgbaColor=[1, 1, 1, 1 if visible else 0], physicsClientId=self._client)

    # ---------------------------------------------------------------- lifetime
    @property
    def client(self) -> int:
        """The private pybullet client id (pass it as physicsClientId)."""
        return self._client

    def is_connected(self) -> bool:
        """False once closed, or once a GUI window was closed by its user."""
        return self._client >= 0 and bool(p.isConnected(physicsClientId=self._client))

    def close(self) -> None:
        """Disconnect the pybullet client; safe to call twice."""
        if self._client >= 0:
            try:
                p.disconnect(physicsClientId=self._client)
            finally:
                self._client = -1

    def __enter__(self) -> "World":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self) -> None:
        try:
            self.close()
        except Exception:
            pass


def _gray(rgb: np.ndarray) -> np.ndarray:
    """ITU-R 601 luma, as OpenCV computes it."""
    import cv2
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)


def save_view_png(world: World, path: str | Path, scale: int = 1) -> Path:
    """Write the robot's current first-person view as a PNG (``scale`` times larger, nearest neighbour)."""
    from PIL import Image
    if isinstance(scale, bool) or not isinstance(scale, int) or not 1 <= scale <= 16:
        raise BehavenavError(f"scale must be a whole number from 1 to 16, got {scale!r}")
    path = Path(path)
    img = Image.fromarray(world.camera())
    if scale > 1:
        img = img.resize((img.width * scale, img.height * scale), Image.NEAREST)
    return save_png(img, path)
