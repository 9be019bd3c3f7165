"""``behavenav world`` in-process, and the map pictures it draws."""
from __future__ import annotations

import math

import numpy as np
import pytest
from PIL import Image

from agent.cli import main
from agent.errors import BehavenavError
from agent.graph import graphs_equal, load_graph, triplets
from agent.ground_truth import behavioral_graph, summary
from sim.floorplan import generate
from sim.map_png import BEHAVIOR_COLOURS, FLOOR, MAX_SIDE_PX, WALL, _Canvas, auto_scale, render_map, save_map_png


def _run(capsys, *argv):
    code = main(["world", *argv])
    out, err = capsys.readouterr()
    return code, out, err


def _usage_error(capsys, *argv):
    with pytest.raises(SystemExit) as exc:
        main(["world", *argv])
    out, err = capsys.readouterr()
    return exc.value.code, out, err


def _assert_one_line_error(code, err):
    assert code == 2
    assert "Traceback" not in err
    lines = [ln for ln in err.splitlines() if ln.strip() and not ln.startswith("usage:")]
    assert len(lines) == 1, err
    assert "error" in lines[0]
    return lines[0]


# ---------------------------------------------------------------------------------------- happy path

def test_world_writes_png_and_graph_that_reloads_equal(tmp_path, capsys):
    png, gjson = tmp_path / "x.png", tmp_path / "g.json"
    code, out, err = _run(capsys, "--seed", "3", "--png", str(png), "--graph-out", str(gjson))
    assert code == 0, err
    with Image.open(png) as im:
        assert im.format == "PNG"
        im.verify()
    with Image.open(png) as im:
        assert min(im.size) > 200
    expected = behavioral_graph(generate(3))
    assert graphs_equal(load_graph(gjson), expected)


def test_summary_reports_the_building(tmp_path, capsys):
    code, out, _ = _run(capsys, "--seed", "4", "--offices", "20")
    assert code == 0
    plan = generate(4, offices=20)
    g = behavioral_graph(plan)
    w, h = plan.size
    assert "seed 4" in out
    for label, n in (("offices", 20), ("corridors", len(plan.corridors)), ("junctions", len(plan.junctions)),
                     ("halls", len(plan.halls)), ("landmarks", len(plan.landmarks))):
        assert any(line.split()[:2] == [label, str(n)] for line in out.splitlines()), f"{label} {n} missing:\n{out}"
    assert f"{w:.1f} m x {h:.1f} m" in out
    assert f"{g.number_of_nodes()} nodes, {g.number_of_edges()} edges" in out
    for behavior, n in summary(g).items():
        assert f"{behavior} {n}" in out
    assert len(out.splitlines()) <= 24, "more than one screen"


def test_overlay_and_triplets(tmp_path, capsys):
    png, txt = tmp_path / "m.png", tmp_path / "g.txt"
    code, _, err = _run(capsys, "--seed", "2", "--halls", "2", "--offices", "24", "--png", str(png),
                        "--overlay-graph", "--triplets-out", str(txt))
    assert code == 0, err
    assert triplets(load_graph(txt)) == triplets(behavioral_graph(generate(2, offices=24, halls=2)))
    plain = render_map(generate(2, offices=24, halls=2))
    with Image.open(png) as im:
        assert im.size[1] > plain.size[1], "the overlay adds a legend above the map"


def test_same_seed_same_outputs(tmp_path, capsys):
    for k in (1, 2):
        assert _run(capsys, "--seed", "6", "--png", str(tmp_path / f"{k}.png"),
                    "--graph-out", str(tmp_path / f"{k}.json"))[0] == 0
    assert (tmp_path / "1.png").read_bytes() == (tmp_path / "2.png").read_bytes()
    assert (tmp_path / "1.json").read_text() == (tmp_path / "2.json").read_text()


def test_view_png_renders_or_says_clearly_why_not(tmp_path, capsys):
    view = tmp_path / "view.png"
    try:
        import sim.world  # noqa: F401
        has_world = True
    except ImportError:
        has_world = False
    code, out, err = _run(capsys, "--seed", "1", "--view-png", str(view), "--view-scale", "2")
    if has_world:
        assert code == 0, err
        with Image.open(view) as im:
            assert im.format == "PNG"
            assert im.size[0] >= 2 * 32 and im.size[0] > im.size[1]
            n_colours = len(im.convert("RGB").getcolors(maxcolors=1 << 20) or ())
        assert n_colours > 20, "a blank view"
        assert "facing the door of O1" in out
    else:
        line = _assert_one_line_error(code, err)
        assert "--view-png" in line and "sim.world" in line
        assert not view.exists()


# ---------------------------------------------------------------------------------------- bad arguments

@pytest.mark.parametrize("argv,words", [
    (["--offices", "-1"], ["offices", ">= 1"]),
    (["--offices", "0"], ["offices"]),
    (["--halls", "-2"], ["halls"]),
    (["--seed", "-5"], ["seed"]),
    (["--offices", "100000"], ["offices"]),
    (["--scale", "0"], ["scale"]),
    (["--overlay-graph"], ["--png"]),
    (["--graph-out", "g.txt"], [".json"]),
    (["--view-scale", "0"], ["--view-scale"]),
])
def test_bad_values_exit_2_with_one_line(capsys, argv, words):
    code, out, err = _run(capsys, *argv)
    line = _assert_one_line_error(code, err)
    for w in words:
        assert w in line, line
    assert out == ""


@pytest.mark.parametrize("argv", [["--offices", "many"], ["--offices", "2.5"], ["--seed", "x"], ["--offices"]])
def test_non_integers_exit_2_with_one_line(capsys, argv):
    code, _, err = _usage_error(capsys, *argv)
    line = _assert_one_line_error(code, err)
    assert argv[0] in line


def test_unknown_option_exits_2(capsys):
    code, _, err = _usage_error(capsys, "--bogus")
    assert code == 2 and "--bogus" in err and "Traceback" not in err


@pytest.mark.parametrize("option", ["--png", "--graph-out", "--triplets-out", "--view-png"])
def test_unwritable_output_path(tmp_path, capsys, option):
    name = "out.json" if option == "--graph-out" else "out.png"
    target = tmp_path / "missing-folder" / name
    code, out, err = _run(capsys, option, str(target))
    line = _assert_one_line_error(code, err)
    assert str(target) in line and option in line
    code, out, err = _run(capsys, option, str(tmp_path))
    line = _assert_one_line_error(code, err)
    assert "directory" in line


# ---------------------------------------------------------------------------------------- the picture

def _pixel(img, cv, x, y):
    px, py = cv.px(x, y)
    return img.getpixel((int(px), int(py)))


def test_map_colours_walls_doors_and_north_up():
    plan = generate(3)
    scale = auto_scale(plan)
    img = render_map(plan, scale_px_per_m=scale)
    header = img.size[1] - int(math.ceil(plan.size[1] * scale))
    # find the map's top from the image: the first row, from the top, painted in the floor's solid colour
    top = next(y for y in range(img.size[1]) if img.getpixel((img.size[0] // 2, y)) == FLOOR["solid"])
    cv = _Canvas(plan, scale, 16, top)
    assert 0 < top < header
    for o in plan.offices:
        inside = _pixel(img, cv, o.rect.x0 + 0.3, o.rect.y0 + 0.3)
        assert inside == (FLOOR["labelled"] if o.label else FLOOR["office"]), (o.id, inside)
        assert _pixel(img, cv, o.rect.x0, o.rect.y0 + 0.3) == WALL, f"{o.id}: no wall drawn"
        d = o.door
        # the middle of the opening is not wall
        sample = _pixel(img, cv, d.x - d.normal[0] * 0.3 + d.normal[1] * 0.3, d.y - d.normal[1] * 0.3 - d.normal[0] * 0.3)
        assert sample != WALL
    for h in plan.halls:
        assert _pixel(img, cv, h.rect.x1 - 0.5, h.rect.y0 + 1.5) == FLOOR["hall"]
    c = plan.corridors[0]
    assert _pixel(img, cv, *c.point((c.s0 + c.s1) / 2 + 3.1, 0.6)) in (FLOOR["corridor"], FLOOR["hall"])
    # north is up: the northernmost office is drawn above the southernmost
    north = max(plan.offices, key=lambda o: o.rect.y1)
    south = min(plan.offices, key=lambda o: o.rect.y0)
    assert cv.px(*north.rect.center)[1] < cv.px(*south.rect.center)[1]


def test_graph_overlay_uses_behavior_colours():
    plan = generate(3)
    g = behavioral_graph(plan)
    img = render_map(plan, graph=g)
    colours = {c for _, c in img.getcolors(maxcolors=1 << 20)}
    present = {b for _, _, b in g.edges(data="behavior")}
    for b in present:
        assert BEHAVIOR_COLOURS[b] in colours, f"no {b} edge drawn"
    assert len(set(BEHAVIOR_COLOURS.values())) == len(BEHAVIOR_COLOURS)


def test_trajectory_is_drawn(tmp_path):
    plan = generate(3)
    c = plan.corridors[0]
    path = [c.point(c.s0 + 1.5), c.point((c.s0 + c.s1) / 2)]
    plain = render_map(plan)
    with_path = render_map(plan, trajectory=path)
    assert plain.size == with_path.size
    assert plain.tobytes() != with_path.tobytes()
    with pytest.raises(BehavenavError):
        render_map(plan, trajectory=[(1.0, "north")])


def test_marks_are_drawn_red_when_not_ok():
    """Exploration's trajectory picture numbers where activations ended; a failed one is red."""
    plan = generate(3)
    c = plan.corridors[0]
    x, y = c.point((c.s0 + c.s1) / 2)
    plain = render_map(plan)
    ok = render_map(plan, marks=[(x, y, "7", True)])
    bad = render_map(plan, marks=[(x, y, "7", False)])
    assert plain.tobytes() != ok.tobytes() != bad.tobytes()
    red = lambda img: int((np.asarray(img) == (220, 0, 0)).all(axis=2).sum())
    assert red(bad) > red(ok) == red(plain)


def test_120_offices_stay_under_the_size_limit(tmp_path):
    plan = generate(11, offices=120)
    out = save_map_png(plan, tmp_path / "big.png", graph=behavioral_graph(plan))
    with Image.open(out) as im:
        assert max(im.size) <= MAX_SIDE_PX + 200
        assert im.size[0] > 1000


def test_bad_scale_and_unwritable_picture(tmp_path):
    plan = generate(0)
    with pytest.raises(BehavenavError):
        render_map(plan, scale_px_per_m=-1)
    with pytest.raises(BehavenavError):
        render_map(plan, scale_px_per_m=10_000)
    (tmp_path / "afile").write_text("")                 # a folder that is a file: cannot be made
    with pytest.raises(BehavenavError) as err:
        save_map_png(plan, tmp_path / "afile" / "m.png")
    assert "m.png" in str(err.value)
    assert save_map_png(plan, tmp_path / "new" / "m.png").is_file()     # a missing folder is made
