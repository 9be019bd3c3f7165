"""Training of the navigational behaviors by supervised imitation of the expert (paper §III-B, §IV-A).

    behavenav train --model oo --data /tmp/bn-data/nav --out /tmp/bn-train [--epochs E] [--seed S]

``--data`` is a ``behavenav datagen`` dataset folder, or a folder whose sub-folders are such datasets
(e.g. one per family); every shard of the family's behaviors found there is used, and for ``oio`` those
of ``oo`` too (``ALSO_TRAIN_ON``: they train the net's left and right branches and its shared layers).

* **Validation on held-out buildings**: every ``VAL_EVERY``-th building (by seed, of those the family's
  shards were recorded in) is kept out of training; the validation loss picks the epoch whose weights
  are kept (early stopping), and its per-command RMSE goes into the report and the weight file's meta.
* **Frame stacks** (short-term memory, see ``agent.models``): a frame's stack holds the *expert* frames
  of the same episode ``stride, 2*stride, ...`` steps earlier (jitter and recovery views share the
  expert's past), padded with the episode's first frame -- what :class:`agent.models.FrameStack` builds
  at run time.
* **Mirror augmentation**: each training frame is flipped left-right with probability 1/2 (vy and omega
  negated, left/right subgoals swapped: ``ool`` mirrored is an ``oor``): the buildings have no handedness,
  so this doubles the data for free and balances left and right turns.
* **Omega as a choice** for ``oo`` and ``oio`` (``CONFIG[...]["omega_bins"]``, see ``agent.models``):
  vx and vy are regressed (MSE), omega is classified into bins (cross-entropy on a two-hot label, weight
  ``OMEGA_CE``), so that "turn left" and "turn right" in front of a blank wall stay two modes instead of
  averaging to a deadlock; at run time :class:`agent.behaviors.Behavior` keeps to the mode it chose.
* Images are normalised by the mean/std of the training frames (stored in the net).  Adam, batches of
  256, batch norm after every convolution but the last, as in the paper; the learning rate starts at
  1e-3 (not the paper's 1e-4: with the few epochs a CPU affords, 1e-4 had not converged) and decays
  on a cosine schedule.
* Deterministic: ``torch.manual_seed(seed)`` for the initial weights, a seeded permutation for the batch
  order, ``torch.use_deterministic_algorithms``; same data, seed and thread count, same weights.

Writes ``OUT/<family>.pt`` (agent.weights format), ``OUT/<family>-loss.png`` and ``OUT/<family>-report.json``.
"""
from __future__ import annotations

import json
import math
import shlex
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from agent.errors import BehavenavError
from agent.vocabulary import BEHAVIORS, FAMILY_OF, SUBGOALS

#: families, in the paper's order (plus oio); ``behavenav train --model NAME`` accepts these
MODELS: tuple[str, ...] = ("cf", "io", "oo", "ch", "cc", "oio")

#: per family: frame stack (memory) and default epochs.  oo and oio start anywhere in an office.
#: oo and oio choose a way to turn (omega bins, see agent.models) instead of averaging left and right.
CONFIG: dict[str, dict[str, int]] = {
    "cf": {"frames": 1, "stride": 1, "epochs": 12, "omega_bins": 0},
    "io": {"frames": 1, "stride": 1, "epochs": 12, "omega_bins": 0},
    "oo": {"frames": 4, "stride": 3, "epochs": 12, "omega_bins": 15},
    "ch": {"frames": 1, "stride": 1, "epochs": 12, "omega_bins": 0},
    "cc": {"frames": 1, "stride": 1, "epochs": 12, "omega_bins": 0},
    "oio": {"frames": 4, "stride": 3, "epochs": 12, "omega_bins": 15},
}
#: families whose frames also train another family's net, on their own subgoal branches: oio learns from
#: oo's frames too.  Both leave an office from any pose, and oo's left/right branches share the
#: convolutions and the fully connected layer with oio's straight one, so about three times oio's frames
#: teach the shared layers to leave an office (validation, oio training seeds 0, 1, 2 on the same oio
#: data: 586, 580, 587 of 600 trials with oo's frames, 567, 540, 569 without; see the README).  Only
#: oio's frames train oio's branch; the epoch kept is the one with the least validation loss on all frames.
ALSO_TRAIN_ON: dict[str, tuple[str, ...]] = {"oio": ("oo",)}
OMEGA_CE = 0.1      # weight of the omega cross-entropy next to the vx/vy MSE
WIDTH = 16          # first conv's channels (see agent.models.NavNet); inference ~1 ms on one core
BATCH = 256
LR = 1e-3
DAGGER_REPEAT = 3   # DAgger frames count this many times per epoch
VAL_EVERY = 6       # every 6th building of a family's data is a validation building
#: subgoal columns of the mirror image: left <-> right, straight stays
MIRROR = [SUBGOALS.index({"left": "right", "right": "left"}.get(g, g)) for g in SUBGOALS]
FIELDS = ("gray", "cmd", "subgoal", "kind", "building", "episode", "step")


def behaviors_of(family: str) -> list[str]:
    return [b for b in BEHAVIORS if FAMILY_OF[b] == family]


def datasets(data: str | Path) -> list[Path]:
    """``data`` itself if it is a dataset folder, else its sub-folders that are (sorted)."""
    data = Path(data)
    if (data / "manifest.json").is_file():
        return [data]
    if not data.is_dir():
        raise BehavenavError(f"--data {data} does not exist")
    found = sorted(p for p in data.iterdir() if (p / "manifest.json").is_file())
    if not found:
        raise BehavenavError(f"--data {data} is not a datagen dataset (no manifest.json) and holds none")
    return found


def training_behaviors(family: str) -> list[str]:
    """The behaviors whose frames train ``family``'s net: its own, then those of ALSO_TRAIN_ON."""
    return behaviors_of(family) + [b for f in ALSO_TRAIN_ON.get(family, ()) for b in behaviors_of(f)]


def load_family(data: str | Path, family: str, frames: int, stride: int,
                max_shards: int | None = None, also: bool = False) -> dict[str, np.ndarray]:
    """All frames of ``family`` under ``data`` (with ``also``, of :func:`training_behaviors`): pooled
    images ``x`` (N, 60, 80) uint16 (2x2 sums), ``cmd``, ``subgoal``, ``building``, ``kind``,
    ``episode``, ``step``, ``dagger`` (from a :func:`dagger` dataset), ``own`` (a frame of ``family``
    itself) and ``stack`` (N, frames): row indices into ``x`` of each frame's stack (itself first)."""
    from agent.models import pool_sum_u16
    from sim.dataset import load_shard, shard_paths
    parts, base = [], 0
    for folder in datasets(data):
        is_dagger = json.loads((folder / "manifest.json").read_text()).get("kind") == "dagger"
        paths = shard_paths(folder, training_behaviors(family) if also else behaviors_of(family))
        own = set(shard_paths(folder, behaviors_of(family)))
        for path in paths[:max_shards] if max_shards else paths:
            s = load_shard(path, FIELDS)
            n = len(s["kind"])
            if n == 0:
                continue
            stack = np.empty((n, frames), np.int64)
            stack[:, 0] = np.arange(n)
            expert = np.flatnonzero(s["kind"] == 0)
            key = {(int(e), int(t)): int(i) for e, t, i in zip(s["episode"][expert], s["step"][expert], expert)}
            first = {}
            for e, t, i in sorted(zip(s["episode"][expert].tolist(), s["step"][expert].tolist(), expert.tolist())):
                first.setdefault(e, i)
            for j in range(1, frames):
                for r in range(n):
                    e, t = int(s["episode"][r]), int(s["step"][r])
                    stack[r, j] = key.get((e, max(t - j * stride, 0)), first[e])
            parts.append({"x": pool_sum_u16(s["gray"]), "cmd": s["cmd"].astype(np.float32),
                          "subgoal": s["subgoal"].astype(np.float32), "building": s["building"],
                          "kind": s["kind"], "episode": s["episode"] + 0, "step": s["step"],
                          "stack": stack + base, "dagger": np.full(n, is_dagger),
                          "own": np.full(n, path in own)})
            base += n
    if not any(p["own"][0] for p in parts):
        raise BehavenavError(f"no {family!r} frames ({' '.join(behaviors_of(family))}) in --data {data}")
    return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}


def _init_from(net, path: str | Path) -> None:
    """Start ``net`` from the weights in ``path`` (another family's, e.g. oio from oo: both leave an
    office from any pose, and oo has five times the frames); the architecture must match."""
    from agent.weights import load_state, load_weights
    ckpt = load_weights(path, None)
    if ckpt.get("arch") != net.arch():
        raise BehavenavError(f"weight file {path} has architecture {ckpt.get('arch')}, the model to train "
                             f"has {net.arch()}; --init needs the same one")
    load_state(net, ckpt, path)


def split_buildings(building: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Boolean masks (train, val) over frames: every VAL_EVERY-th building (sorted seeds, starting with
    the second) is validation; with a single building there is no validation."""
    seeds = np.unique(building)
    val_seeds = seeds[1::VAL_EVERY] if len(seeds) > 1 else seeds[:0]
    val = np.isin(building, val_seeds)
    return ~val, val


def _batch(d: dict, idx: np.ndarray, scale: np.ndarray, flip: np.ndarray | None = None):
    """Images (B, frames, 60, 80), subgoals and scaled commands of frames ``idx``; rows where ``flip``
    is true are mirrored left-right (image flipped, vy and omega negated, left/right subgoals swapped)."""
    import torch
    x = torch.from_numpy(d["x"][d["stack"][idx]].astype(np.float32)) / 4.0     # (B, frames, 60, 80)
    g = d["subgoal"][idx]
    y = d["cmd"][idx] / scale
    if flip is not None and flip.any():
        f = torch.from_numpy(flip)
        x[f] = x[f].flip(-1)
        g = g.copy()
        y = y.copy()
        g[flip] = g[flip][:, MIRROR]
        y[flip, 1:] *= -1
    return x, torch.from_numpy(g), torch.from_numpy(y.astype(np.float32))


def evaluate(net, d: dict, idx: np.ndarray, batch: int = 1024) -> dict[str, float]:
    """Loss (MSE in scaled units) and RMSE per command (m/s, m/s, rad/s) of ``net`` on frames ``idx``."""
    import torch
    from agent.models import SCALE
    net.eval()
    se = np.zeros(3)
    with torch.inference_mode():
        for k in range(0, len(idx), batch):
            x, g, y = _batch(d, idx[k:k + batch], SCALE)
            se += ((net(x, g) - y) ** 2).sum(0).double().numpy()
    n = max(len(idx), 1)
    mse = se / n
    rmse = np.sqrt(mse) * SCALE
    return {"loss": float(mse.mean()), "rmse_vx": float(rmse[0]), "rmse_vy": float(rmse[1]),
            "rmse_omega": float(rmse[2]), "frames": int(len(idx))}


def step_loss(net, x, g, y):
    """Training loss of one batch: MSE of the scaled velocities, or with omega bins MSE of (vx, vy)
    plus OMEGA_CE x the cross-entropy of omega's two-hot label."""
    import torch
    from agent.models import two_hot
    out = net.branch(x, g)
    if not net.omega_bins:
        return ((out - y) ** 2).mean()
    mse = ((out[:, :2] - y[:, :2]) ** 2).mean()
    ce = -(two_hot(y[:, 2], net.centres) * torch.log_softmax(out[:, 2:], dim=1)).sum(1).mean()
    return mse + OMEGA_CE * ce


def loss_plot(path: Path, title: str, train: list[float], val: list[float], best: int | None) -> Path:
    """Train and validation loss per epoch (log scale) as a PNG, drawn with Pillow."""
    from PIL import Image, ImageDraw
    W, H, L, R, T, B = 640, 400, 70, 20, 40, 50
    img = Image.new("RGB", (W, H), "white")
    d = ImageDraw.Draw(img)
    vals = [v for v in train + val if v > 0 and math.isfinite(v)] or [1.0]
    lo, hi = math.log10(min(vals)), math.log10(max(vals))
    if hi - lo < 1e-6:
        lo, hi = lo - 0.5, hi + 0.5
    n = max(len(train), len(val), 2)
    X = lambda i: L + (W - L - R) * i / (n - 1)
    Y = lambda v: T + (H - T - B) * (hi - math.log10(max(v, 1e-12))) / (hi - lo)
    d.rectangle([L, T, W - R, H - B], outline="black")
    for k in range(5):
        v = 10 ** (lo + (hi - lo) * k / 4)
        d.line([L - 4, Y(v), L, Y(v)], fill="black")
        d.text((4, Y(v) - 6), f"{v:.2e}", fill="black")
    for i in range(n):
        d.text((X(i) - 4, H - B + 6), str(i + 1), fill="black")
    for series, colour in ((train, (30, 90, 200)), (val, (220, 80, 30))):
        pts = [(X(i), Y(v)) for i, v in enumerate(series)]
        if len(pts) > 1:
            d.line(pts, fill=colour, width=2)
        for x, y in pts:
            d.ellipse([x - 3, y - 3, x + 3, y + 3], fill=colour)
    if best is not None and best < len(val):
        d.ellipse([X(best) - 6, Y(val[best]) - 6, X(best) + 6, Y(val[best]) + 6], outline="black", width=2)
    d.text((L, 12), f"{title}  (blue: train, orange: validation buildings; o: kept)", fill="black")
    d.text((W // 2 - 20, H - 20), "epoch", fill="black")
    img.save(path)
    return path


def train(model: str, data: str | Path, out: str | Path, epochs: int | None = None, seed: int = 0, *,
          width: int = WIDTH, frames: int | None = None, stride: int | None = None, batch: int = BATCH,
          lr: float = LR, flip: bool = True, max_shards: int | None = None, omega_bins: int | None = None,
          init: str | Path | None = None, progress: bool = True) -> dict[str, Any]:
    """Train family ``model`` on ``data``; write weights, loss plot and report to ``out``; return the report."""
    import torch
    from tqdm import tqdm
    from agent.models import SCALE, NavNet
    from agent.weights import save_weights
    if model not in MODELS:
        raise BehavenavError(f"unknown navigational behavior model {model!r}; accepted: {' '.join(MODELS)}")
    t0 = time.perf_counter()
    cfg = CONFIG[model]
    frames = cfg["frames"] if frames is None else frames
    stride = cfg["stride"] if stride is None else stride
    epochs = cfg["epochs"] if epochs is None else int(epochs)
    omega_bins = cfg["omega_bins"] if omega_bins is None else int(omega_bins)
    if epochs < 1:
        raise BehavenavError(f"epochs must be >= 1, got {epochs}")
    torch.manual_seed(seed)
    net = NavNet(frames, stride, width, omega_bins=omega_bins)
    if init is not None:            # a bad --init fails before the data are read
        _init_from(net, init)
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    d = load_family(data, model, frames, stride, max_shards, also=True)
    tr_mask, va_mask = split_buildings(d["building"])
    tr, va = np.flatnonzero(tr_mask), np.flatnonzero(va_mask)
    # DAgger frames (states the learned policy visits) are few: each is seen DAGGER_REPEAT times an epoch
    tr = np.concatenate([tr] + [tr[d["dagger"][tr]]] * (DAGGER_REPEAT - 1))
    load_s = time.perf_counter() - t0

    torch.use_deterministic_algorithms(True)
    if init is None:
        px = d["x"][np.unique(d["stack"][tr])].astype(np.float64) / 4.0
        mean, std = float(px.mean()), float(px.std())
        del px
        net.set_normalisation(mean, std)
    else:                       # fine-tuning keeps the normalisation the weights were trained with
        mean, std = float(net.mean), float(net.std)
    steps_per_epoch = max(1, math.ceil(len(tr) / batch))
    opt = torch.optim.Adam(net.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=epochs * steps_per_epoch, eta_min=lr * 0.02)
    rng = np.random.default_rng(seed)
    hist_train, hist_val, val_reports = [], [], []
    best, best_state, best_epoch = math.inf, None, 0
    bar = tqdm(total=epochs * steps_per_epoch, desc=f"train {model}", unit="batch", disable=not progress,
               file=sys.stderr, dynamic_ncols=True)
    for epoch in range(epochs):
        net.train()
        order = tr[rng.permutation(len(tr))]
        tot, cnt = 0.0, 0
        for k in range(0, len(order), batch):
            rows = order[k:k + batch]
            x, g, y = _batch(d, rows, SCALE, rng.random(len(rows)) < 0.5 if flip else None)
            loss = step_loss(net, x, g, y)
            opt.zero_grad(set_to_none=True)
            loss.backward()
            opt.step()
            sched.step()
            tot += loss.item() * len(x)
            cnt += len(x)
            bar.update(1)
            bar.set_postfix(epoch=epoch + 1, loss=f"{tot / cnt:.4f}")
        hist_train.append(tot / max(cnt, 1))
        rep = evaluate(net, d, va if len(va) else tr)
        val_reports.append(rep)
        hist_val.append(rep["loss"])
        if rep["loss"] < best:
            best, best_epoch = rep["loss"], epoch
            best_state = {k: v.detach().clone() for k, v in net.state_dict().items()}
        bar.set_postfix(epoch=epoch + 1, loss=f"{hist_train[-1]:.4f}", val=f"{rep['loss']:.4f}")
    bar.close()
    torch.use_deterministic_algorithms(False)
    net.load_state_dict(best_state)
    seconds = time.perf_counter() - t0
    meta = {
        "command": "behavenav " + " ".join(shlex.quote(a) for a in sys.argv[1:]) if Path(sys.argv[0]).name == "behavenav"
        else " ".join(shlex.quote(a) for a in sys.argv),
        "family": model, "behaviors": behaviors_of(model), "data": [str(p) for p in datasets(data)],
        "also_trained_on": list(ALSO_TRAIN_ON.get(model, ())),
        "own_train_frames": int(d["own"][tr].sum()), "own_val_frames": int(d["own"][va].sum()),
        "seed": seed, "epochs": epochs, "mirror_augmentation": flip, "best_epoch": best_epoch + 1, "batch": batch, "lr": lr,
        "optimizer": "Adam, cosine decay", "omega_bins": omega_bins, "init": None if init is None else str(init),
        "loss": "MSE of (vx/MAX_VX, vy/MAX_VY, omega/MAX_OMEGA)" if not omega_bins else
        f"MSE of (vx/MAX_VX, vy/MAX_VY) + {OMEGA_CE} x cross-entropy of omega/MAX_OMEGA's two-hot bins",
        "image_mean": mean, "image_std": std,
        "train_frames": int(len(tr)), "val_frames": int(len(va)),
        "dagger_frames": int(d["dagger"].sum()), "dagger_repeat": DAGGER_REPEAT,
        "train_buildings": sorted(int(b) for b in np.unique(d["building"][tr])),
        "val_buildings": sorted(int(b) for b in np.unique(d["building"][va])),
        "train_loss": hist_train, "val_loss": hist_val, "val": val_reports[best_epoch],
        "train_seconds": round(seconds, 1), "load_seconds": round(load_s, 1),
        "threads": torch.get_num_threads(), "torch": str(torch.__version__),
    }
    path = save_weights(out / f"{model}.pt", model, net.arch(), net.state_dict(), meta)
    plot = loss_plot(out / f"{model}-loss.png", f"{model}", hist_train, hist_val, best_epoch)
    report = {"weights": str(path), "loss_plot": str(plot), "val": val_reports[best_epoch],
              "best_epoch": best_epoch + 1, "epochs": epochs, "train_frames": int(len(tr)),
              "val_frames": int(len(va)), "val_buildings": meta["val_buildings"], "seconds": round(seconds, 1)}
    (out / f"{model}-report.json").write_text(json.dumps(report, indent=1) + "\n")
    return report


# ---------------------------------------------------------------------------------------------
# DAgger: the learned policy drives, the expert labels the states it visits
# ---------------------------------------------------------------------------------------------

DAGGER_OFF_ROUTE = 1.0      # m from the expert's route: its labels are not trusted beyond, the run stops


def dagger(family: str, weights: str | Path, out: str | Path, episodes: int, seed: int = 100,
           beta: float = 0.2, maps: int = 50, offices: int = 16, shard_episodes: int = 8,
           progress: bool = True, hard_edges: float = 1.0) -> dict:
    """One DAgger round: record ``episodes`` runs per behavior of ``family`` on TRAIN buildings in which
    the learned behavior (``weights``) drives (the expert's command instead with probability ``beta`` per
    step) and every visited frame is labelled with the expert's command at that pose (a fresh
    :class:`sim.expert.Expert` on the episode's RRT* route).  A run ends at the episode's success, the
    expert's goal, ``DAGGER_OFF_ROUTE`` metres off the route, or a step limit.  Writes a dataset folder
    that :func:`load_family` reads like a datagen one (frames are ``kind`` expert; ``step`` orders them
    for the frame stacks).  Deterministic given the arguments (and the weights)."""
    import warnings
    from tqdm import tqdm
    from agent.behaviors import Behavior, load_net
    from sim import datagen
    from sim.episodes import demonstrate, sample_episode, success
    from sim.expert import Expert
    from sim.splits import building_seed
    from sim.world import World
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    net, _ = load_net(family, weights)
    rng = np.random.default_rng(seed)
    behs = behaviors_of(family)
    have: dict[str, list[int]] = {b: [] for b in behs}
    from agent.ground_truth import behavioral_graph
    from sim.floorplan import generate

    def building(s: int):
        plan = generate(s, offices)
        return plan, behavioral_graph(plan)

    for i in range(maps):
        s = building_seed("train", i)
        present = {b for _, _, b in building(s)[1].edges(data="behavior")}
        for b in behs:
            if b in present:
                have[b].append(s)
    shards, t0 = [], time.perf_counter()
    bar = tqdm(total=episodes * len(behs), desc=f"dagger {family}", unit="episode", disable=not progress,
               file=sys.stderr, dynamic_ncols=True)
    for b in behs:
        for k, first in enumerate(range(0, episodes, shard_episodes)):
            bseed = have[b][(k * 7 + seed) % len(have[b])]
            plan, graph = building(bseed)
            cols: dict[str, list] = {f: [] for f in ("gray", "cmd", "subgoal", "behavior", "kind", "pose",
                                                     "building", "episode", "step")}
            stats = {"runs": 0, "success": 0, "off_route": 0}
            with World(plan) as world:
                for e in range(first, min(first + shard_episodes, episodes)):
                    bar.update(1)
                    es = int(np.random.SeedSequence([seed, BEHAVIORS.index(b), e]).generate_state(1)[0] & 0x7FFFFFFF)
                    try:
                        with warnings.catch_warnings():
                            warnings.simplefilter("ignore")
                            ep = sample_episode(plan, b, es, graph, hard_edges=hard_edges)
                            demo = demonstrate(plan, ep, graph, time_limit=30.0)
                    except BehavenavError:
                        continue
                    if not demo.success:
                        continue
                    expert, pol = Expert(demo.path, ep.goal[2]), Behavior(b, net)
                    world.reset_robot(*ep.start)
                    stats["runs"] += 1
                    for step in range(2 * len(demo.rollout.steps) + 60):
                        pose = world.pose()
                        label = expert.command(pose)
                        if expert.done:
                            break
                        if float(np.min(np.hypot(*(demo.path.xy - pose[:2]).T))) > DAGGER_OFF_ROUTE:
                            stats["off_route"] += 1
                            break
                        img = world.camera_gray()
                        act = pol.act(img)
                        for f, v in (("gray", img), ("cmd", label), ("subgoal", ep.subgoal),
                                     ("behavior", BEHAVIORS.index(b)), ("kind", 0), ("pose", pose),
                                     ("building", bseed), ("episode", e), ("step", step)):
                            cols[f].append(v)
                        world.step(*(label if rng.random() < beta else act))
                        if success(b, plan, world.pose(), ep.edge, graph):
                            stats["success"] += 1
                            break
            n = len(cols["gray"])
            arrays = {"gray": np.array(cols["gray"], np.uint8).reshape(n, 120, 160),
                      "cmd": np.array(cols["cmd"], np.float32).reshape(n, 3),
                      "subgoal": np.array(cols["subgoal"], np.float32).reshape(n, 3),
                      "behavior": np.array(cols["behavior"], np.int8), "kind": np.array(cols["kind"], np.int8),
                      "pose": np.array(cols["pose"], np.float32).reshape(n, 3),
                      "building": np.array(cols["building"], np.int32),
                      "episode": np.array(cols["episode"], np.int32), "step": np.array(cols["step"], np.int32)}
            name = f"{b}-dagger-{k:05d}.npz"
            (out / name).write_bytes(datagen.npz_bytes(arrays))
            shards.append({"file": name, "behavior": b, "building": bseed, "frames": n, **stats})
    bar.close()
    manifest = {"format": datagen.FORMAT, "version": datagen.FORMAT_VERSION, "kind": "dagger",
                "family": family, "weights": str(weights), "seed": seed, "beta": beta, "episodes": episodes,
                "hard_edges": hard_edges,
                "frames": sum(s["frames"] for s in shards), "shards": shards,
                "seconds": round(time.perf_counter() - t0, 1)}
    (out / "manifest.json").write_text(json.dumps(manifest, indent=1) + "\n")
    return {k: v for k, v in manifest.items() if k != "shards"} | {
        "runs": sum(s["runs"] for s in shards), "success": sum(s["success"] for s in shards)}


def main(argv: list[str] | None = None) -> int:
    """``python -m agent.train_behaviors dagger --family oo --weights W --episodes N --out DIR``."""
    import argparse
    ap = argparse.ArgumentParser(prog="python -m agent.train_behaviors",
                                 description="DAgger data: learned behavior drives, expert labels")
    sub = ap.add_subparsers(dest="cmd", required=True)
    d = sub.add_parser("dagger")
    d.add_argument("--family", required=True, choices=MODELS)
    d.add_argument("--weights", required=True, help="folder of <family>.pt, or a .pt file")
    d.add_argument("--episodes", type=int, required=True, help="episodes per behavior of the family")
    d.add_argument("--out", required=True)
    d.add_argument("--seed", type=int, default=100)
    d.add_argument("--beta", type=float, default=0.2, help="chance per step that the expert drives")
    d.add_argument("--offices", type=int, default=16)
    d.add_argument("--maps", type=int, default=50, help="training buildings to draw from (default 50)")
    d.add_argument("--shard-episodes", type=int, default=8,
                   help="episodes per shard; each shard is one building (fewer: more buildings; default 8)")
    d.add_argument("--hard-edges", type=float, default=1.0, metavar="W",
                   help="iol/ior: weight of edges by a facing or neighbouring door (see sim.episodes; default 1)")
    a = ap.parse_args(argv)
    try:
        print(json.dumps(dagger(a.family, a.weights, a.out, a.episodes, a.seed, a.beta, a.maps, a.offices,
                                a.shard_episodes, hard_edges=a.hard_edges)))
    except BehavenavError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    sys.exit(main())
