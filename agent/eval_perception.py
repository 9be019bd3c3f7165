"""``behavenav eval perception``: pd and lmpd on evaluation buildings, with landmark designs held out.

For each of ``--buildings`` evaluation buildings (``building_seed('eval', i)``, never used for training)
its pictures are redrawn from the held-out designs (``design % 5 == 0``; no training building ever
shows one, see :mod:`agent.train_perception`), and the views of :func:`render_building_views` are
rendered with ``--seed``:

* **pd**: accuracy and confusion matrix (rows: true place type, columns: predicted) over the place
  views, the same number in offices, corridors and halls (buildings without a hall give none); and
  accuracy by the distance to the wall straight ahead (WALL_AHEAD_BINS), per type and over all;
* **lmpd**: a memory is written from the building's tour views (three per picture, key regions chosen
  by the network itself, no boxes) of four places in five (every fifth place, by name, is left
  unwritten), then every other view is asked.  Accuracy: views whose most visible picture has at least
  100 pixels and marks a written place, answered with that place (and, counted apart, answered with
  any written place whose picture has 100 pixels in the view: two pictures side by side are both
  right).  Unwritten rejection: views of the
  unwritten places' pictures answered None.  False detection rate: views
  with no picture pixel at all (place views that show none, and landmark poses re-rendered with every
  picture hidden) that are answered with any place.  Passing accuracy: views that look along a
  picture's wall, as the executor's cf sees it while it drives past (35-85 deg off the picture's normal,
  steeper than any other view), answered with that place; counted apart from the accuracy.

``--png-dir DIR`` draws what went wrong, for a person to judge whether one frame could have told:
``pd-failures.png`` (every misclassified place view, true and predicted type, distance to the wall
ahead) and ``lmpd-failures.png`` (wrongly answered views of written pictures, the picture's box in red).
"""
from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np

from agent.errors import BehavenavError
from agent.vocabulary import PLACE_TYPES


#: at most this many frames per failure sheet (the first ones, in building order)
SHEET_MAX = 60
#: pd's views binned by the distance to the wall straight ahead (m): its errors are near walls, where
#: a corridor's end, an office's wall and a hall's corner look alike (session 17, val: 98 of 113 wrong
#: views were wrong for a net 1.5 times as wide as well)
WALL_AHEAD_BINS = (0.0, 2.0, 3.0, 4.5, float("inf"))
SHEET_COLUMNS = 6


def evaluate(buildings: int = 10, seed: int = 0, pd_weights=None, lmpd_weights=None, offices: int = 16,
             place_views: int = 30, landmark_views: int = 4, progress: bool = True, passing_views: int = 4,
             png_dir=None) -> dict:
    """The perception report as a dict (see the module docstring); with ``png_dir``, the failure
    sheets too (under ``"pngs"``: path, views drawn, views wrong)."""
    from tqdm import tqdm
    from agent.perception import LandmarkDetector, PlaceDetector
    from agent.train_perception import (MIN_LANDMARK_PX, evaluate_lmpd_buildings, pd_confusion,
                                        perception_building, render_building_views)
    from sim.splits import building_seed
    import torch
    if buildings < 1:
        raise BehavenavError(f"--buildings must be >= 1, got {buildings}")
    if passing_views < 0:
        raise BehavenavError(f"--passing-views must be >= 0, got {passing_views}")
    t0 = time.time()
    torch.set_num_threads(1)
    pd, lm = PlaceDetector(pd_weights), LandmarkDetector(lmpd_weights)
    conf = np.zeros((len(PLACE_TYPES), len(PLACE_TYPES)), int)
    by_ahead = np.zeros((len(PLACE_TYPES), len(WALL_AHEAD_BINS) - 1, 2), int)    # type, bin, (correct, views)
    parts = []
    pd_tiles, lm_tiles = [], []
    for i in tqdm(range(buildings), desc="eval perception", unit="building", disable=not progress):
        bseed = building_seed("eval", i)
        plan = perception_building(bseed, "eval", offices)
        views = render_building_views(plan, seed * 1_000_003 + bseed, place_views, landmark_views,
                                      passing_views=passing_views)
        m = views["kind"] == 0
        if m.any():
            pred = pd.predict_batch(views["rgb"][m])
            true = views["place_type"][m].astype(int)
            conf += np.array(pd_confusion(pred, true))
            wall_m = _wall_ahead(plan, views["pose"][m])
            ahead = np.digitize(wall_m, WALL_AHEAD_BINS[1:-1])
            np.add.at(by_ahead, (true, ahead, 0), (pred == true).astype(int))
            np.add.at(by_ahead, (true, ahead, 1), 1)
            if png_dir is not None:
                pd_tiles += _pd_failure_tiles(views, np.flatnonzero(m), pred, true, wall_m, bseed)
        fails: list | None = [] if png_dir is not None else None
        parts.append(evaluate_lmpd_buildings(lm, [views], failures=fails))
        if fails:
            lm_tiles += _lmpd_failure_tiles(views, fails, bseed)
    n = int(conf.sum())
    sums = {k: sum(p[k] for p in parts) for k in ("correct", "images", "false_detections", "negatives",
                                                  "hidden_false", "hidden", "places_written",
                                                  "unwritten_rejected", "unwritten", "passing_correct", "passing",
                                                  "sibling_correct", "sibling_images", "in_view_correct",
                                                  "in_view_images", "edge_correct", "edge_images")}
    by_n: dict[str, list[int]] = {}
    for p in parts:
        for k, v in p["views_by_picture_pixels"].items():
            got = by_n.setdefault(k, [0, 0])
            got[0] += p["correct_by_picture_pixels"][k]
            got[1] += v
    pngs = {}
    if png_dir is not None:
        from sim.sheet import save_sheet
        for name, tiles in (("pd", pd_tiles), ("lmpd", lm_tiles)):
            if tiles:
                path = save_sheet(tiles[:SHEET_MAX], Path(png_dir) / f"{name}-failures.png", SHEET_COLUMNS)
                pngs[name] = {"path": str(path), "drawn": min(len(tiles), SHEET_MAX), "wrong": len(tiles)}
    return {
        "pngs": pngs,
        "pd": {"accuracy": float(np.trace(conf) / max(1, n)), "confusion": conf.tolist(), "classes": list(PLACE_TYPES),
               "images": n, "weights": str(pd.path), **_by_wall_ahead(by_ahead)},
        "lmpd": {"accuracy": sums["correct"] / max(1, sums["images"]),
                 "false_detection_rate": sums["false_detections"] / max(1, sums["negatives"]),
                 "false_detection_rate_hidden_pictures": sums["hidden_false"] / max(1, sums["hidden"]),
                 "unwritten_rejection_rate": sums["unwritten_rejected"] / max(1, sums["unwritten"]),
                 "unwritten_views": sums["unwritten"],
                 "passing_accuracy": sums["passing_correct"] / sums["passing"] if sums["passing"] else None,
                 "passing_views": sums["passing"],
                 "sibling_accuracy": sums["sibling_correct"] / sums["sibling_images"] if sums["sibling_images"] else None,
                 "sibling_views": sums["sibling_images"],
                 "accuracy_any_picture_in_view": sums["in_view_correct"] / max(1, sums["in_view_images"]),
                 "accuracy_picture_at_frame_edge": (sums["edge_correct"] / sums["edge_images"]
                                                    if sums["edge_images"] else None),
                 "views_picture_at_frame_edge": sums["edge_images"],
                 "accuracy_picture_inside_frame": ((sums["correct"] - sums["edge_correct"])
                                                   / (sums["images"] - sums["edge_images"])
                                                   if sums["images"] > sums["edge_images"] else None),
                 "images": sums["images"], "negatives": sums["negatives"], "places_written": sums["places_written"],
                 "min_picture_pixels": MIN_LANDMARK_PX,
                 "accuracy_by_picture_pixels": {k: (c / t if t else None) for k, (c, t) in by_n.items()},
                 "views_by_picture_pixels": {k: t for k, (c, t) in by_n.items()},
                 "weights": str(lm.path)},
        "buildings": buildings, "seed": seed, "offices": offices, "designs": "held out (design % 5 == 0)",
        "seconds": round(time.time() - t0, 1),
    }


def _wall_ahead(plan, poses: np.ndarray) -> np.ndarray:
    """Each pose's distance (m) to the wall straight ahead."""
    from agent.train_perception import free_ahead
    from sim.kinematics import wall_boxes
    boxes = wall_boxes(plan)
    return np.array([free_ahead(boxes, *(float(v) for v in p)) for p in poses])


def _bin_names() -> list[str]:
    lo, hi = WALL_AHEAD_BINS[:-1], WALL_AHEAD_BINS[1:]
    return [f"{a:g}-{b:g} m" if np.isfinite(b) else f">={a:g} m" for a, b in zip(lo, hi)]


def _by_wall_ahead(by: np.ndarray) -> dict:
    """The report's pd accuracy by distance to the wall ahead: over all types, and per type."""
    names = _bin_names()
    acc = lambda c, t: float(c / t) if t else None      # noqa: E731
    tot = by.sum(0)
    return {"accuracy_by_wall_ahead": {k: acc(*tot[i]) for i, k in enumerate(names)},
            "views_by_wall_ahead": {k: int(tot[i, 1]) for i, k in enumerate(names)},
            "accuracy_by_type_and_wall_ahead": {c: {k: acc(*by[j, i]) for i, k in enumerate(names)}
                                                for j, c in enumerate(PLACE_TYPES)},
            "views_by_type_and_wall_ahead": {c: {k: int(by[j, i, 1]) for i, k in enumerate(names)}
                                             for j, c in enumerate(PLACE_TYPES)}}


def _pd_failure_tiles(views: dict, rows: np.ndarray, pred: np.ndarray, true: np.ndarray, wall_m: np.ndarray,
                      bseed: int) -> list:
    """A tile per wrong answer among the place views ``rows`` (``wall_m``: their distances to the wall ahead)."""
    from sim.sheet import tile
    out = []
    for j in np.flatnonzero(pred != true):
        x, y, yaw = (float(v) for v in views["pose"][rows[j]])
        out.append(tile(views["rgb"][rows[j]],
                        f"{PLACE_TYPES[true[j]]} seen as {PLACE_TYPES[pred[j]]}\n"
                        f"building {bseed} view {rows[j]}\n"
                        f"({x:.1f}, {y:.1f}) {np.degrees(yaw):.0f} deg, wall {wall_m[j]:.1f} m ahead"))
    return out


def _lmpd_failure_tiles(views: dict, fails: list, bseed: int) -> list:
    from agent.train_perception import KIND_NAMES
    from sim.sheet import tile
    return [tile(views["rgb"][i], f"{truth} answered {answer or 'unknown'}\n"
                                  f"building {bseed} view {i} ({KIND_NAMES[int(views['kind'][i])]})\n"
                                  f"picture {int(views['landmark_pixels'][i])} px",
                 views["landmark_box"][i])
            for _, i, truth, answer in fails]


def format_report(r: dict) -> str:
    pd, lm = r["pd"], r["lmpd"]
    w = max(len(c) for c in PLACE_TYPES)
    lines = [f"perception on {r['buildings']} evaluation buildings (seed {r['seed']}), landmark designs held out",
             "",
             f"pd   accuracy {pd['accuracy']:.4f} on {pd['images']} place views",
             "     confusion (rows true, columns predicted):",
             "     " + " " * w + "".join(f"{c:>10}" for c in pd["classes"])]
    for c, row in zip(pd["classes"], pd["confusion"]):
        lines.append(f"     {c:<{w}}" + "".join(f"{v:>10}" for v in row))
    names = list(pd["views_by_wall_ahead"])
    lines += ["     by distance to the wall ahead (accuracy, views):",
              "     " + " " * w + "".join(f"{k:>16}" for k in names)]
    for c in [*pd["classes"], "all"]:
        acc = pd["accuracy_by_wall_ahead"] if c == "all" else pd["accuracy_by_type_and_wall_ahead"][c]
        views = pd["views_by_wall_ahead"] if c == "all" else pd["views_by_type_and_wall_ahead"][c]
        cells = [f"{acc[k]:.3f} ({views[k]})" if views[k] else "- (0)" for k in names]
        lines.append(f"     {c:<{w}}" + "".join(f"{v:>16}" for v in cells))
    lines += ["",
              f"lmpd accuracy {lm['accuracy']:.4f} on {lm['images']} views with a picture >= {lm['min_picture_pixels']} px "
              f"({lm['places_written']} places written)",
              f"     answered with any written picture in view (>= {lm['min_picture_pixels']} px), not only the most "
              f"visible one: {lm['accuracy_any_picture_in_view']:.4f}",
              f"     false detections {lm['false_detection_rate']:.4f} on {lm['negatives']} views without a picture "
              f"(pictures hidden: {lm['false_detection_rate_hidden_pictures']:.4f})",
              f"     unwritten pictures rejected {lm['unwritten_rejection_rate']:.4f} on {lm['unwritten_views']} views "
              f"(every 5th place of a building left out of its memory)",
              (f"     passing views (looking along the picture's wall, as cf drives past) {lm['passing_accuracy']:.4f} "
               f"on {lm['passing_views']} views" if lm["passing_views"] else "     no passing views"),
              (f"     pictures that share both colours with another written one {lm['sibling_accuracy']:.4f} "
               f"on {lm['sibling_views']} views" if lm.get("sibling_views") else "     no pictures that share both colours"),
              (f"     picture cut by the frame's edge {lm['accuracy_picture_at_frame_edge']:.4f} on "
               f"{lm['views_picture_at_frame_edge']} views, inside the frame "
               f"{lm['accuracy_picture_inside_frame']:.4f} on {lm['images'] - lm['views_picture_at_frame_edge']}"
               if lm["views_picture_at_frame_edge"] and lm["accuracy_picture_inside_frame"] is not None
               else f"     pictures cut by the frame's edge: {lm['views_picture_at_frame_edge']} views"),
              "     accuracy by picture size: " + ", ".join(
                  f"{k} {v:.3f} ({lm['views_by_picture_pixels'][k]})" if v is not None else f"{k} - (0)"
                  for k, v in lm["accuracy_by_picture_pixels"].items()),
              "", f"({r['seconds']} s)"]
    for name, png in r.get("pngs", {}).items():
        part = "" if png["drawn"] == png["wrong"] else f", the first {png['drawn']} of {png['wrong']}"
        lines.append(f"{name} failures drawn in {png['path']} ({png['drawn']} views{part})")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    report = evaluate(args.buildings, args.seed, args.pd, args.lmpd, args.offices, args.place_views,
                      args.landmark_views, progress=not args.quiet, passing_views=args.passing_views,
                      png_dir=args.png_dir)
    print(format_report(report))
    if args.json:
        path = Path(args.json)
        try:
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(json.dumps(report, indent=1))
        except OSError as exc:
            raise BehavenavError(f"cannot write {path}: {exc.strerror or exc}") from None
    return 0


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("perception", help="pd and lmpd accuracy on evaluation buildings (designs held out)",
                              description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=0, metavar="S", help="seed of the rendered views (default 0)")
    p.add_argument("--buildings", type=int, default=10, metavar="N", help="evaluation buildings (default 10)")
    p.add_argument("--json", metavar="PATH", help="also write the report as JSON")
    p.add_argument("--pd", metavar="PATH", help="pd weight file (default: the shipped agent/weights/pd.pt)")
    p.add_argument("--lmpd", metavar="PATH", help="lmpd weight file (default: the shipped agent/weights/lmpd.pt)")
    p.add_argument("--offices", type=int, default=16, metavar="K", help="offices per building (default 16)")
    p.add_argument("--place-views", type=int, default=30, metavar="N", help="place views per place type and building")
    p.add_argument("--landmark-views", type=int, default=4, metavar="N", help="test views per picture")
    p.add_argument("--passing-views", type=int, default=4, metavar="N",
                   help="views per picture along its wall, as a cf drives past it (default 4; 0: none)")
    p.add_argument("--png-dir", metavar="DIR", default=None,
                   help="draw the misclassified views into DIR/pd-failures.png and DIR/lmpd-failures.png")
    p.add_argument("--quiet", action="store_true", help="no progress bar")
    p.set_defaults(func=run)
    return p
