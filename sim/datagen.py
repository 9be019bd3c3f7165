"""Expert demonstrations recorded as image/label shards (paper §III-A, "Expert demonstrations" items 4-6).

How one episode is recorded, and why:

* The expert's route comes from :func:`sim.episodes.demonstrate` (RRT* + spline, checked open-loop in
  sim.kinematics).  It is then **driven again in the PyBullet World** (the world's ``step`` is the ground
  truth of motion), with a fresh :class:`sim.expert.Expert` queried at the *world's* pose every period:
  the label of a frame is the command the expert gives at exactly the pose the frame was rendered from.
  Episodes whose world run does not end in :func:`sim.episodes.success` are redrawn (new seed).
* Each expert frame gets two **jitter** views at yaw +-``jitter_deg`` (the paper's +-5 degrees), and
  with probability ``recovery_rate`` a **recovery** view (DAgger-style): the pose shifted sideways by up
  to ``recovery_offset`` m and turned by up to ``recovery_heading_deg``, where the disc is free.  Their
  labels come from a *copy* of the expert (its progress and turning state at that moment), queried at the
  perturbed pose: the expert is a feedback controller, so that is the corrective command.  Perturbed
  views are rendered with the robot moved there (its body would otherwise show in a shifted view) and
  put back before the next step, so they never change the recorded trajectory.
* Frames are gray 160x120 uint8 (what the navigational behaviors use).  **RGB** (for ``lmpd``) is kept
  only where it is useful: expert frames (not jitter/recovery, which add little for landmarks) in which
  a landmark covers at least ``landmark_min_pixels`` (100 px, about one 7x7 VGG cell of the image), plus
  every ``rgb_every``-th expert frame as negatives ("no landmark" views); ``rgb_index`` maps a frame to
  its RGB row or -1.  That is about one frame in seven, instead of tripling the size.
* Landmark labels come from the segmentation mask of the *same* render as the image (one render per
  frame): the most visible landmark's id, pixel count, bounding box (x0, y0, x1, y1; x1/y1 exclusive)
  and the graph place it marks.

Datasets: one shard per ``shard_episodes`` episodes of one behavior, all in one building (one World
per shard; buildings cycle over the ones of ``maps`` that have such an edge).  Everything in a shard is
a function of (parameters, behavior, shard index): seeds are derived from them, never from the worker,
and shards are written deterministically (fixed zip timestamps), so a shard is byte-identical whatever
the number of workers, and after a resume.  Shards are written atomically (temporary file + rename) and
carry their own metadata, so an interrupted run keeps finished shards and a rerun only does the rest.
"""
from __future__ import annotations

import copy
import hashlib
import io
import json
import math
import multiprocessing as mp
import os
import signal
import warnings
import zipfile
from dataclasses import asdict, dataclass, field, fields
from pathlib import Path
from typing import Any, Callable, Iterable

import numpy as np

from agent.errors import BehavenavError
from agent.vocabulary import BEHAVIORS, PLACE_TYPES
from sim.robot import CONTROL_DT, FOV_DEG, IMAGE_HEIGHT, IMAGE_WIDTH, ROBOT_RADIUS

FORMAT = "behavenav-datagen"
FORMAT_VERSION = 1
MANIFEST = "manifest.json"
KINDS: tuple[str, ...] = ("expert", "jitter", "recovery")
MAX_ATTEMPTS = 4            # episode draws per episode slot before it is given up (counted as failed)
ROUTE_TIME_LIMIT = 30.0     # s; the planner's safety net, far above its iteration budget (reproducibility)
_ZIP_TIME = (1980, 1, 1, 0, 0, 0)


@dataclass(frozen=True)
class DatagenConfig:
    """Everything that decides a dataset's content (and nothing else: workers and Ray do not)."""
    behaviors: tuple[str, ...]
    episodes: int                      # per behavior
    seed: int = 0
    split: str = "train"
    maps: int = 50                     # buildings building_seed(split, 0..maps-1)
    offices: int = 16
    shard_episodes: int = 16
    rgb: bool = True
    rgb_every: int = 10
    landmark_min_pixels: int = 100
    jitter_deg: float = 5.0
    recovery_rate: float = 0.2
    recovery_offset: float = 0.4
    recovery_heading_deg: float = 25.0
    hard_edges: float = 1.0            # io edges by a facing/neighbouring door weigh 1 + (W-1) x hardness

    def check(self) -> "DatagenConfig":
        """Raise BehavenavError (one clear line) for anything out of range."""
        from sim.splits import SPLITS
        if not self.behaviors:
            raise BehavenavError("no behavior given; known behaviors: " + " ".join(BEHAVIORS))
        for b in self.behaviors:
            if b not in BEHAVIORS:
                raise BehavenavError(f"unknown behavior {b!r}; known behaviors: {' '.join(BEHAVIORS)} (or 'all')")
        if len(set(self.behaviors)) != len(self.behaviors):
            raise BehavenavError(f"behavior listed twice: {' '.join(self.behaviors)}")
        for name in ("episodes", "maps", "offices", "shard_episodes", "rgb_every"):
            v = getattr(self, name)
            if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                raise BehavenavError(f"--{name.replace('_', '-')} must be a whole number >= 1, got {v!r}")
        if isinstance(self.seed, bool) or not isinstance(self.seed, int) or self.seed < 0:
            raise BehavenavError(f"--seed must be a whole number >= 0, got {self.seed!r}")
        if self.split not in SPLITS:
            raise BehavenavError(f"unknown split {self.split!r}; accepted: {', '.join(SPLITS)}")
        if not (math.isfinite(self.hard_edges) and self.hard_edges >= 1.0):
            raise BehavenavError(f"--hard-edges must be a number >= 1, got {self.hard_edges!r}")
        if not 0.0 <= self.recovery_rate <= 1.0:
            raise BehavenavError(f"recovery rate must be between 0 and 1, got {self.recovery_rate}")
        for name in ("jitter_deg", "recovery_offset", "recovery_heading_deg", "landmark_min_pixels"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0):
                raise BehavenavError(f"{name.replace('_', '-')} must be a number >= 0, got {v!r}")
        return self

    def params(self) -> dict[str, Any]:
        """JSON form, with the image geometry, which also decides the content."""
        d = asdict(self)
        d["behaviors"] = list(self.behaviors)
        if self.hard_edges == 1.0:      # the default draws as before: datasets made before it keep their key
            del d["hard_edges"]
        d.update(width=IMAGE_WIDTH, height=IMAGE_HEIGHT, fov_deg=FOV_DEG, control_dt=CONTROL_DT,
                 format_version=FORMAT_VERSION)
        return d

    def key(self) -> str:
        """Short hash of :meth:`params`: stamped into every shard, so a shard of other parameters is never
        mistaken for a finished one."""
        return hashlib.sha256(json.dumps(self.params(), sort_keys=True).encode()).hexdigest()[:16]

    @classmethod
    def from_params(cls, params: dict[str, Any]) -> "DatagenConfig":
        names = {f.name for f in fields(cls)}
        d = {k: v for k, v in params.items() if k in names}
        d["behaviors"] = tuple(d["behaviors"])
        return cls(**d)


@dataclass(frozen=True)
class ShardTask:
    """One shard: episodes ``first .. first + count - 1`` of ``behavior``, all in building ``building``."""
    behavior: str
    index: int
    first: int
    count: int
    building: int

    @property
    def name(self) -> str:
        return f"{self.behavior}-{self.index:05d}.npz"


# ---------------------------------------------------------------------------------------------
# buildings and shards
# ---------------------------------------------------------------------------------------------

def _building(seed: int, offices: int):
    from agent.ground_truth import behavioral_graph
    from sim.floorplan import generate
    plan = generate(seed, offices)
    return plan, behavioral_graph(plan)


def buildings_with(cfg: DatagenConfig) -> dict[str, list[int]]:
    """Behavior -> seeds of the ``maps`` buildings that have an edge of it (error if none has)."""
    from sim.splits import building_seed
    seeds = [building_seed(cfg.split, i) for i in range(cfg.maps)]
    have: dict[str, list[int]] = {b: [] for b in cfg.behaviors}
    for s in seeds:
        present = {b for _, _, b in _building(s, cfg.offices)[1].edges(data="behavior")}
        for b in cfg.behaviors:
            if b in present:
                have[b].append(s)
    for b, ss in have.items():
        if not ss:
            raise BehavenavError(f"none of the {cfg.maps} {cfg.split} buildings of {cfg.offices} offices has a "
                                 f"{b!r} edge; use more --maps or --offices")
    return have


def shard_tasks(cfg: DatagenConfig) -> list[ShardTask]:
    """All shards of the dataset, in a fixed order (behavior, then index)."""
    have = buildings_with(cfg)
    tasks = []
    for b in cfg.behaviors:
        for k, first in enumerate(range(0, cfg.episodes, cfg.shard_episodes)):
            tasks.append(ShardTask(b, k, first, min(cfg.shard_episodes, cfg.episodes - first),
                                   have[b][k % len(have[b])]))
    return tasks


def _episode_seed(cfg: DatagenConfig, behavior: str, episode: int, attempt: int) -> int:
    ss = np.random.SeedSequence([cfg.seed, BEHAVIORS.index(behavior), episode, attempt])
    return int(ss.generate_state(1)[0] & 0x7FFFFFFF)


# ---------------------------------------------------------------------------------------------
# recording
# ---------------------------------------------------------------------------------------------

def render(world, pose: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """RGB (H, W, 3) and segmentation (H, W) of ONE render from ``pose`` (the robot is moved there).

    World.camera and World.visible_landmarks render once each; :meth:`World.render` gives both from
    one render, which halves the cost; tests check it against ``camera_gray`` and ``visible_landmarks``.
    """
    if tuple(world.pose()) != tuple(pose):
        world.reset_robot(*pose)
    return world.render()


def gray_of(rgb: np.ndarray) -> np.ndarray:
    """ITU-R 601 luma exactly as World.camera_gray computes it."""
    import cv2
    return cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)


@dataclass
class _Frames:
    """Per-frame columns of one shard, filled frame by frame."""
    cols: dict[str, list] = field(default_factory=lambda: {k: [] for k in (
        "gray", "cmd", "subgoal", "behavior", "place_type", "landmark", "landmark_pixels", "landmark_box",
        "landmark_place", "pose", "building", "episode", "step", "kind", "rgb_index")})
    rgb: list[np.ndarray] = field(default_factory=list)

    def __len__(self) -> int:
        return len(self.cols["gray"])

    def extend(self, other: "_Frames") -> None:
        base = len(self.rgb)
        for k, v in other.cols.items():
            self.cols[k] += [i + base if i >= 0 else -1 for i in v] if k == "rgb_index" else v
        self.rgb += other.rgb


def _record_frame(out: _Frames, world, plan, cfg: DatagenConfig, landmarks: dict[int, Any], pose, cmd,
                  kind: int, behavior: str, subgoal, episode: int, step: int, building: int) -> None:
    rgb, seg = render(world, pose)
    ids, counts = np.unique(seg, return_counts=True)
    best, best_n = -1, 0
    for body, n in zip(ids.tolist(), counts.tolist()):
        if body in landmarks and n > best_n:
            best, best_n = body, n
    box, lid, place = (-1, -1, -1, -1), -1, ""
    if best >= 0:
        rows, cols = np.nonzero(seg == best)
        box = (int(cols.min()), int(rows.min()), int(cols.max()) + 1, int(rows.max()) + 1)
        lid, place = landmarks[best].id, landmarks[best].place
    c = out.cols
    keep_rgb = cfg.rgb and kind == 0 and (best_n >= max(1, cfg.landmark_min_pixels) or step % cfg.rgb_every == 0)
    c["rgb_index"].append(len(out.rgb) if keep_rgb else -1)
    if keep_rgb:
        out.rgb.append(rgb)
    pt = plan.place_type_at(pose[0], pose[1])
    c["gray"].append(gray_of(rgb))
    c["cmd"].append(cmd)
    c["subgoal"].append(subgoal)
    c["behavior"].append(BEHAVIORS.index(behavior))
    c["place_type"].append(PLACE_TYPES.index(pt) if pt in PLACE_TYPES else -1)
    c["landmark"].append(lid)
    c["landmark_pixels"].append(best_n)
    c["landmark_box"].append(box)
    c["landmark_place"].append(place)
    c["pose"].append(pose)
    c["building"].append(building)
    c["episode"].append(episode)
    c["step"].append(step)
    c["kind"].append(kind)


def record_episode(world, plan, graph, episode, demo, cfg: DatagenConfig, index: int,
                   rng: np.random.Generator) -> _Frames | None:
    """Drive ``demo``'s route in ``world`` closed-loop with the expert and record frames (see module
    docstring); None when the world run does not succeed (the caller draws another episode)."""
    from sim.episodes import success
    from sim.expert import Expert
    landmarks = {world.landmark_bodies[lm.id]: lm for lm in plan.landmarks}
    out = _Frames()
    expert = Expert(demo.path, episode.goal[2])
    world.reset_robot(*episode.start)
    jit = math.radians(cfg.jitter_deg)
    max_steps = 2 * len(demo.rollout.steps) + 50
    args = dict(behavior=episode.behavior, subgoal=episode.subgoal, episode=index, building=plan.seed)
    for step in range(max_steps):
        pose = world.pose()
        cmd = expert.command(pose)
        if expert.done:
            break
        _record_frame(out, world, plan, cfg, landmarks, pose, cmd, 0, step=step, **args)
        if jit > 0:
            for sign in (-1.0, 1.0):
                jp = (pose[0], pose[1], pose[2] + sign * jit)
                _record_frame(out, world, plan, cfg, landmarks, jp, copy.copy(expert).command(jp), 1, step=step, **args)
        if cfg.recovery_rate > 0 and rng.random() < cfg.recovery_rate:
            for _ in range(5):
                lat = rng.uniform(-cfg.recovery_offset, cfg.recovery_offset)
                dh = rng.uniform(-1, 1) * math.radians(cfg.recovery_heading_deg)
                x, y = pose[0] - math.sin(pose[2]) * lat, pose[1] + math.cos(pose[2]) * lat
                if world.clearance(x, y) > ROBOT_RADIUS + 0.02:
                    rp = (x, y, pose[2] + dh)
                    _record_frame(out, world, plan, cfg, landmarks, rp, copy.copy(expert).command(rp), 2,
                                  step=step, **args)
                    break
        if tuple(world.pose()) != tuple(pose):
            world.reset_robot(*pose)
        world.step(*cmd)
    if not expert.done or not success(episode.behavior, plan, world.pose(), episode.edge, graph):
        return None
    return out


_WORLDS: dict[tuple[int, int], tuple[Any, Any, Any]] = {}


def _world_for(building: int, offices: int):
    """(plan, graph, World) of a building; a process keeps the last one (shards of one building in a
    row reuse it)."""
    key = (building, offices)
    if key not in _WORLDS:
        close_worlds()
        from sim.world import World
        plan, graph = _building(building, offices)
        _WORLDS[key] = (plan, graph, World(plan, fov_deg=FOV_DEG, control_dt=CONTROL_DT,
                                           width=IMAGE_WIDTH, height=IMAGE_HEIGHT))
    return _WORLDS[key]


def close_worlds() -> None:
    """Close the World this process keeps (see :func:`_world_for`)."""
    for _, _, w in _WORLDS.values():
        w.close()
    _WORLDS.clear()


def make_shard(params: dict[str, Any], task: ShardTask) -> tuple[dict[str, Any], bytes]:
    """Record one shard; return its metadata and its .npz bytes (the caller writes them).

    Takes the config as plain params so that it pickles the same way for multiprocessing and Ray.
    """
    from sim.episodes import demonstrate, sample_episode
    cfg = DatagenConfig.from_params(params)
    plan, graph, world = _world_for(task.building, cfg.offices)
    frames, done, failed, unrepro = _Frames(), [], 0, 0
    for e in range(task.first, task.first + task.count):
        rng = np.random.default_rng([cfg.seed, BEHAVIORS.index(task.behavior), e, 7])
        for attempt in range(MAX_ATTEMPTS):
            try:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always", RuntimeWarning)
                    ep = sample_episode(plan, task.behavior, _episode_seed(cfg, task.behavior, e, attempt), graph,
                                        hard_edges=cfg.hard_edges)
                    demo = demonstrate(plan, ep, graph, time_limit=ROUTE_TIME_LIMIT)
                unrepro += sum("not reproducible" in str(w.message) for w in caught)
            except BehavenavError:
                continue
            got = record_episode(world, plan, graph, ep, demo, cfg, e, rng) if demo.success else None
            if got is not None:
                frames.extend(got)
                done.append(e)
                break
        else:
            failed += 1
    arrays = _arrays(frames)
    meta = {"file": task.name, "behavior": task.behavior, "index": task.index, "building": task.building,
            "key": cfg.key(), "episodes": len(done), "episode_ids": done, "failed_episodes": failed,
            "unreproducible_routes": unrepro, "frames": len(frames), "rgb_frames": len(frames.rgb),
            "kinds": {k: int((arrays["kind"] == i).sum()) for i, k in enumerate(KINDS)},
            "sums": _sums(arrays)}
    arrays["meta"] = np.array(json.dumps(meta, sort_keys=True))
    return meta, npz_bytes(arrays)


def _arrays(f: _Frames) -> dict[str, np.ndarray]:
    c, n = f.cols, len(f)
    H, W = IMAGE_HEIGHT, IMAGE_WIDTH
    return {
        "gray": np.array(c["gray"], np.uint8).reshape(n, H, W),
        "rgb": np.array(f.rgb, np.uint8).reshape(len(f.rgb), H, W, 3),
        "rgb_index": np.array(c["rgb_index"], np.int32),
        "cmd": np.array(c["cmd"], np.float32).reshape(n, 3),
        "subgoal": np.array(c["subgoal"], np.float32).reshape(n, 3),
        "behavior": np.array(c["behavior"], np.int8),
        "place_type": np.array(c["place_type"], np.int8),
        "landmark": np.array(c["landmark"], np.int16),
        "landmark_pixels": np.array(c["landmark_pixels"], np.int32),
        "landmark_box": np.array(c["landmark_box"], np.int16).reshape(n, 4),
        "landmark_place": np.array(c["landmark_place"], dtype=str) if n else np.zeros(0, "<U1"),
        "pose": np.array(c["pose"], np.float32).reshape(n, 3),
        "building": np.array(c["building"], np.int32),
        "episode": np.array(c["episode"], np.int32),
        "step": np.array(c["step"], np.int32),
        "kind": np.array(c["kind"], np.int8),
    }


def _sums(a: dict[str, np.ndarray]) -> dict[str, Any]:
    """Exact (integer) pixel sums and float command sums: combined into dataset mean/std by
    :func:`combine_stats` without reading the images again.  Pixel sums go through histograms (exact,
    and much cheaper than squaring every pixel in int64)."""
    v = np.arange(256, dtype=np.int64)

    def moments(pixels: np.ndarray) -> tuple[int, int]:
        h = np.bincount(pixels.ravel(), minlength=256).astype(np.int64)
        return int(h @ v), int(h @ (v * v))

    g, rgb, cmd = a["gray"], a["rgb"], a["cmd"].astype(np.float64)
    ch = [moments(rgb[..., i]) for i in range(3)]
    return {"gray": [*moments(g), int(g.size)],
            "rgb": [[c[0] for c in ch], [c[1] for c in ch], int(rgb.size // 3)],
            "cmd": [cmd.sum(0).tolist(), (cmd * cmd).sum(0).tolist(), int(len(cmd))]}


def combine_stats(shards: Iterable[dict[str, Any]]) -> dict[str, Any]:
    """Dataset mean/std of gray pixels, RGB channels and the three commands, from shard sums."""
    tot: dict[str, list] = {}
    for s in shards:
        for k, (a, b, n) in s["sums"].items():
            if k not in tot:
                tot[k] = [np.zeros_like(np.asarray(a, float)), np.zeros_like(np.asarray(b, float)), 0]
            tot[k][0] = tot[k][0] + np.asarray(a, float)
            tot[k][1] = tot[k][1] + np.asarray(b, float)
            tot[k][2] += n
    out = {}
    for k, (a, b, n) in tot.items():
        mean = a / max(n, 1)
        std = np.sqrt(np.maximum(b / max(n, 1) - mean * mean, 0.0))
        out[k] = {"mean": mean.tolist(), "std": std.tolist(), "count": n}
    return out


def npz_bytes(arrays: dict[str, np.ndarray]) -> bytes:
    """A compressed .npz (np.load reads it) with fixed zip timestamps, so equal arrays give equal bytes
    (np.savez_compressed stamps the current time)."""
    buf = io.BytesIO()
    with zipfile.ZipFile(buf, "w", zipfile.ZIP_DEFLATED) as zf:
        for name, a in arrays.items():
            info = zipfile.ZipInfo(name + ".npy", date_time=_ZIP_TIME)
            info.compress_type = zipfile.ZIP_DEFLATED
            info.external_attr = 0o644 << 16
            with zf.open(info, "w", force_zip64=True) as f:
                np.lib.format.write_array(f, a if a.flags.c_contiguous else np.ascontiguousarray(a), allow_pickle=False)
    return buf.getvalue()


# ---------------------------------------------------------------------------------------------
# the dataset directory
# ---------------------------------------------------------------------------------------------

def _write_atomic(path: Path, data: bytes) -> None:
    """Temporary file in the same folder, fsync, rename: a reader (or a resumed run) sees the whole
    file or none of it."""
    tmp = path.with_name(f".{path.name}.tmp")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def shard_meta(path: Path) -> dict[str, Any] | None:
    """The metadata stamped into a shard, or None if the file is missing or unreadable (partial)."""
    try:
        with np.load(path, allow_pickle=False) as z:
            return json.loads(z["meta"].item())
    except Exception:
        return None


def prepare_dir(out: str | Path, cfg: DatagenConfig, tasks: list[ShardTask],
                overwrite: bool = False) -> tuple[Path, dict[str, dict]]:
    """Check/create ``out``; return it and the shards already finished there with these parameters.

    An existing manifest with other parameters is an error unless ``overwrite`` (then the old manifest,
    shards and temporary files are deleted, and nothing else).  Leftover temporary files are removed.
    """
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise BehavenavError(f"--out {out} is a file, expected a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        probe = out / f".write-test-{os.getpid()}"
        probe.write_bytes(b"")
        probe.unlink()
    except OSError as exc:
        raise BehavenavError(f"cannot write to --out {out}: {exc.strerror or exc}") from None
    man = out / MANIFEST
    for tmp in out.glob(".*.tmp"):
        tmp.unlink()
    if man.exists():
        try:
            old = json.loads(man.read_text())
            same = old.get("params") == cfg.params()
        except (OSError, ValueError):
            old, same = {}, False
        if not same and not overwrite:
            diff = _param_diff(old.get("params", {}), cfg.params())
            raise BehavenavError(f"{out} holds a dataset with other parameters ({diff}); use another --out, "
                                 f"the same parameters to resume, or --overwrite")
        if not same:
            for s in old.get("shards", []):
                (out / s["file"]).unlink(missing_ok=True)
            for f in out.glob("*.npz"):
                if (shard_meta(f) or {}).get("key") is not None:
                    f.unlink()
            man.unlink()
            (out / "contact_sheet.png").unlink(missing_ok=True)
    done = {}
    for t in tasks:
        m = shard_meta(out / t.name)
        if m is not None and m.get("key") == cfg.key():
            done[t.name] = m
    return out, done


def _param_diff(old: dict, new: dict) -> str:
    keys = sorted(k for k in set(old) | set(new) if old.get(k) != new.get(k))
    return ", ".join(f"{k}: {old.get(k)!r} there, {new.get(k)!r} now" for k in keys[:4]) or "unreadable manifest"


def write_manifest(out: Path, cfg: DatagenConfig, tasks: list[ShardTask], done: dict[str, dict]) -> dict:
    """Manifest of the finished shards (rewritten after every shard, atomically)."""
    from sim.splits import building_seed
    shards = []
    for t in tasks:
        if t.name in done:
            m = dict(done[t.name])
            m["bytes"] = (out / t.name).stat().st_size
            shards.append(m)
    per_b = {b: 0 for b in cfg.behaviors}
    eps_b = {b: 0 for b in cfg.behaviors}
    kinds = {k: 0 for k in KINDS}
    for s in shards:
        per_b[s["behavior"]] += s["frames"]
        eps_b[s["behavior"]] += s["episodes"]
        for k, n in s["kinds"].items():
            kinds[k] += n
    manifest = {
        "format": FORMAT, "version": FORMAT_VERSION, "params": cfg.params(),
        "complete": len(shards) == len(tasks),
        "frames": sum(per_b.values()), "episodes": sum(eps_b.values()), "rgb_frames": sum(s["rgb_frames"] for s in shards),
        "behaviors": per_b, "behavior_episodes": eps_b, "kinds": kinds,
        "failed_episodes": sum(s["failed_episodes"] for s in shards),
        "seed": cfg.seed, "split": cfg.split, "offices": cfg.offices,
        "maps": [building_seed(cfg.split, i) for i in range(cfg.maps)],
        "stats": combine_stats(shards), "shards_total": len(tasks),
        "bytes": sum(s["bytes"] for s in shards),
        "shards": shards,
    }
    _write_atomic(out / MANIFEST, (json.dumps(manifest, indent=1) + "\n").encode())
    return manifest


def _ignore_sigint() -> None:
    """Workers leave Ctrl-C to the parent, which stops them (no tracebacks from every worker)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)


def _run_local(params, todo: list[ShardTask], workers: int):
    """Yield (meta, bytes) per shard, in this process or a spawn pool (each worker its own World)."""
    if workers <= 1 or len(todo) <= 1:
        try:
            for t in todo:
                yield make_shard(params, t)
        finally:
            close_worlds()
        return
    pool = mp.get_context("spawn").Pool(min(workers, len(todo)), initializer=_ignore_sigint)
    try:
        yield from pool.imap_unordered(_make_shard_star, [(params, t) for t in todo])
        pool.close()
    finally:
        pool.terminate()
        pool.join()


def _make_shard_star(args):
    return make_shard(*args)


def _run_ray(params, todo: list[ShardTask], workers: int, address: str):
    """Yield (meta, bytes) per shard from Ray tasks.  The driver writes the files, so the cluster needs
    no shared file system; its nodes need behavenav importable (installed, or PYTHONPATH)."""
    from sim.ray_tasks import ray_results
    return ray_results(make_shard, [(params, t) for t in todo], workers, address, retries=2)


def generate_dataset(cfg: DatagenConfig, out: str | Path, *, workers: int = 1, ray_address: str | None = None,
                     overwrite: bool = False, progress: bool = True,
                     on_shard: Callable[[dict], None] | None = None) -> dict:
    """Generate (or resume) the dataset ``cfg`` in folder ``out``; return the manifest.

    Finished shards with the same parameters are kept and skipped; see :func:`prepare_dir`.  On Ctrl-C
    the finished shards and the manifest listing them stay; rerunning resumes.
    """
    cfg.check()
    if isinstance(workers, bool) or not isinstance(workers, int) or workers < 1:
        raise BehavenavError(f"--workers must be a whole number >= 1, got {workers!r}")
    tasks = shard_tasks(cfg)
    out, done = prepare_dir(out, cfg, tasks, overwrite)
    todo = [t for t in tasks if t.name not in done]
    manifest = write_manifest(out, cfg, tasks, done)
    if not todo:
        return manifest
    from tqdm import tqdm
    params = cfg.params()
    results = _run_ray(params, todo, workers, ray_address) if ray_address else _run_local(params, todo, workers)
    bar = tqdm(total=len(tasks), initial=len(done), unit="shard", disable=not progress, desc="datagen",
               postfix={"frames": manifest["frames"]})
    try:
        for meta, data in results:
            _write_atomic(out / meta["file"], data)
            done[meta["file"]] = meta
            manifest = write_manifest(out, cfg, tasks, done)
            bar.set_postfix(frames=manifest["frames"])
            bar.update(1)
            if on_shard:
                on_shard(meta)
    finally:
        bar.close()
        results.close()
    return manifest
