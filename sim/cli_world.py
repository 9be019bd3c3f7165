"""``behavenav world``: generate a building, print a one-screen summary, write pictures and its graph.

    behavenav world --seed 3 --offices 16 --png map.png --overlay-graph --graph-out g.json

Everything it prints or writes is a function of ``--seed``, ``--offices`` and ``--halls`` alone.
"""
from __future__ import annotations

import argparse
import math
import os
import sys
from pathlib import Path

from agent.errors import BehavenavError

#: how far in front of a door (metres, along its outward normal) ``--view-png`` puts the camera
VIEW_DISTANCE = 1.0


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser(
        "world",
        help="generate a building, print its summary, write PNGs and its behavioral graph",
        description="Generate a seeded office building; print its summary; optionally draw its map, "
                    "the robot's first-person view and write its ground-truth behavioral graph.",
    )
    p.add_argument("--seed", type=int, default=0, metavar="N", help="random seed, a whole number >= 0 (default 0)")
    p.add_argument("--offices", type=int, default=16, metavar="K", help="number of offices (default 16)")
    p.add_argument("--halls", type=int, default=None, metavar="H",
                   help="number of halls (default: one per 16 offices)")
    p.add_argument("--png", metavar="PATH", help="write a top-down map picture (PNG)")
    p.add_argument("--overlay-graph", action="store_true",
                   help="draw the behavioral graph (nodes, behavior edges, legend) on the --png map")
    p.add_argument("--scale", type=float, default=None, metavar="PX_PER_M",
                   help="map scale in pixels per metre (default: fit under ~4000 px)")
    p.add_argument("--view-png", metavar="PATH",
                   help="write the robot's first-person view from the first office's entrance, facing its door "
                        "(needs PyBullet)")
    p.add_argument("--view-scale", type=int, default=1, metavar="N",
                   help="enlarge the --view-png picture N times, nearest neighbour (default 1: the camera's pixels)")
    p.add_argument("--gui", action="store_true",
                   help="open the building in a PyBullet window (needs a screen) until the window is closed or Ctrl-C")
    p.add_argument("--graph-out", metavar="FILE.json", help="write the ground-truth graph as node-link JSON")
    p.add_argument("--triplets-out", metavar="FILE.txt", help="write the ground-truth graph as triplet text")
    p.set_defaults(func=run)
    _one_line_errors(p)
    return p


def _one_line_errors(parser: argparse.ArgumentParser) -> None:
    """Bad values (``--offices x``) give one line on stderr and exit 2, like every other user error."""
    def error(message: str):
        print(f"behavenav world: error: {message} (see behavenav world --help)", file=sys.stderr)
        sys.exit(2)
    parser.error = error  # type: ignore[method-assign]


def _check_output(path: str, option: str) -> Path:
    """Fail before any work if ``path`` cannot be written."""
    p = Path(path)
    if not path:
        raise BehavenavError(f"{option}: empty file name")
    if p.is_dir():
        raise BehavenavError(f"{option}: {p} is a directory, expected a file name")
    parent = p.parent if str(p.parent) else Path(".")
    if not parent.exists():
        raise BehavenavError(f"{option}: cannot write {p}: folder {parent} does not exist")
    if not parent.is_dir():
        raise BehavenavError(f"{option}: cannot write {p}: {parent} is not a folder")
    if not os.access(parent, os.W_OK) or (p.exists() and not os.access(p, os.W_OK)):
        raise BehavenavError(f"{option}: cannot write {p}: permission denied")
    return p


def run(args: argparse.Namespace) -> int:
    from agent.ground_truth import behavioral_graph, summary
    from agent.graph import save_graph, to_triplet_text
    from sim.floorplan import generate

    if args.seed is None or args.seed < 0:
        raise BehavenavError(f"--seed must be a whole number >= 0, got {args.seed}")
    if args.offices < 1:
        raise BehavenavError(f"--offices must be a whole number >= 1, got {args.offices}")
    if args.halls is not None and args.halls < 0:
        raise BehavenavError(f"--halls must be a whole number >= 0, got {args.halls}")
    if args.scale is not None and (not math.isfinite(args.scale) or args.scale <= 0):
        raise BehavenavError(f"--scale must be a positive number of pixels per metre, got {args.scale:g}")
    if not 1 <= args.view_scale <= 16:
        raise BehavenavError(f"--view-scale must be a whole number from 1 to 16, got {args.view_scale}")
    if args.overlay_graph and not args.png:
        raise BehavenavError("--overlay-graph draws on the map: give --png PATH too")
    outputs = {}
    for option, value in (("--png", args.png), ("--view-png", args.view_png),
                          ("--graph-out", args.graph_out), ("--triplets-out", args.triplets_out)):
        if value is not None:
            outputs[option] = _check_output(value, option)
    if "--graph-out" in outputs and outputs["--graph-out"].suffix.lower() != ".json":
        raise BehavenavError(f"--graph-out writes node-link JSON: give a .json file name, got "
                             f"{outputs['--graph-out']} (use --triplets-out for triplet text)")
    if len(set(outputs.values())) < len(outputs):
        raise BehavenavError("output options name the same file twice")

    if "--view-png" in outputs or args.gui:
        _world_api()            # fail before printing anything if the PyBullet world is missing
    if args.gui:
        from sim.world import check_gui_available
        check_gui_available()
    plan = generate(args.seed, offices=args.offices, halls=args.halls)
    graph = behavioral_graph(plan)
    print(format_summary(plan, graph, summary(graph)))

    written: list[str] = []
    if "--png" in outputs:
        from sim.map_png import save_map_png
        save_map_png(plan, outputs["--png"], graph=graph if args.overlay_graph else None,
                     scale_px_per_m=args.scale)
        written.append(f"map {outputs['--png']}" + (" (with graph)" if args.overlay_graph else ""))
    if "--graph-out" in outputs:
        save_graph(graph, outputs["--graph-out"])
        written.append(f"graph {outputs['--graph-out']}")
    if "--triplets-out" in outputs:
        path = outputs["--triplets-out"]
        try:
            path.write_text(to_triplet_text(graph), encoding="utf-8")
        except OSError as exc:
            raise BehavenavError(f"cannot write triplet file {path}: {exc.strerror or exc}") from None
        written.append(f"triplets {path}")
    if "--view-png" in outputs:
        pose = save_entrance_view(plan, outputs["--view-png"], scale=args.view_scale)
        written.append(f"view {outputs['--view-png']} (from x={pose[0]:.2f} y={pose[1]:.2f}, "
                       f"yaw={math.degrees(pose[2]):.0f} deg, facing the door of {plan.offices[0].id})")
    for line in written:
        print(f"  wrote       {line}")
    if args.gui:
        _show_gui(plan)
    return 0


def _show_gui(plan) -> None:
    """Keep a PyBullet GUI window on the building open until it is closed or Ctrl-C."""
    import time
    World, _ = _world_api()
    with World(plan, gui=True) as world:
        o = plan.offices[0]
        world.reset_robot(*o.rect.center, 0.0)
        print("  gui         PyBullet window open; close it or press Ctrl-C to quit")
        try:
            while world.is_connected():
                time.sleep(0.1)
        except KeyboardInterrupt:
            pass


def _world_api():
    """``(World, save_view_png)`` from sim.world, imported lazily: pybullet is heavy and optional here."""
    try:
        from sim.world import World, save_view_png
    except ImportError as exc:
        raise BehavenavError(f"--view-png needs the PyBullet world (sim.world with World and save_view_png), "
                             f"which is not available here: {exc}") from None
    return World, save_view_png


def entrance_pose(plan) -> tuple[float, float, float]:
    """(x, y, yaw) in the corridor in front of the first office's door, looking at the door."""
    door = plan.offices[0].door
    nx_, ny_ = door.normal
    return (door.x + nx_ * VIEW_DISTANCE, door.y + ny_ * VIEW_DISTANCE, math.atan2(-ny_, -nx_))


def save_entrance_view(plan, path: Path, scale: int = 1) -> tuple[float, float, float]:
    """Render the robot's camera at :func:`entrance_pose` with the colleague's PyBullet world."""
    World, save_view_png = _world_api()
    pose = entrance_pose(plan)
    world = World(plan)
    try:
        world.reset_robot(*pose)
        save_view_png(world, path, scale=scale) if scale != 1 else save_view_png(world, path)
    except OSError as exc:
        raise BehavenavError(f"cannot write view picture {path}: {exc.strerror or exc}") from None
    finally:
        close = getattr(world, "close", None)
        if callable(close):
            close()
    return pose


def format_summary(plan, graph, per_behavior: dict[str, int]) -> str:
    w, h = plan.size
    labelled = [f"{o.id} {o.label}" for o in plan.offices if o.label]
    designs = len({lm.design for lm in plan.landmarks})
    lines = [
        f"behavenav world: seed {plan.seed}",
        f"  offices     {len(plan.offices)}" + (f"  (named: {', '.join(labelled)})" if labelled else ""),
        f"  corridors   {len(plan.corridors)}",
        f"  junctions   {len(plan.junctions)}",
        f"  halls       {len(plan.halls)}",
        f"  landmarks   {len(plan.landmarks)}  ({designs} distinct designs)",
        f"  size        {w:.1f} m x {h:.1f} m",
        f"  walls       {len(plan.walls)} segments, {len({wl.texture for wl in plan.walls})} textures",
        f"  graph       {graph.number_of_nodes()} nodes, {graph.number_of_edges()} edges",
    ]
    items = [f"{b} {n}" for b, n in per_behavior.items()]
    lines.append("  behaviors   " + "  ".join(items[:6]))
    if items[6:]:
        lines.append("              " + "  ".join(items[6:]))
    return "\n".join(lines)
