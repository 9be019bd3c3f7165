"""Top-down pictures of a floor plan, drawn with Pillow.

``save_map_png(plan, path)`` draws the floor (corridors, halls and offices in distinct light colours),
the walls in black with their door openings, office and hall labels and the landmark pictures on their
walls; optionally the behavioral graph on top (nodes as dots with ids, edges as arrows coloured per
behavior, with a legend) and a trajectory (a polyline with start and end markers).  +y is north, up in
the image.  The scale is chosen so that the picture stays under about 4000 pixels on its long side.
"""
from __future__ import annotations

import colorsys
import math
from functools import lru_cache
from pathlib import Path
from typing import Iterable, Sequence

import numpy as np
from PIL import Image, ImageDraw, ImageFont

from agent.errors import BehavenavError
from sim.png import save_png
from agent.vocabulary import BEHAVIORS, DESCRIPTIONS
from sim.floorplan import CELL, FloorPlan

MAX_SIDE_PX = 4000          # the map part of the image stays under this many pixels
DEFAULT_SCALE = 30.0        # px per metre for small buildings
MIN_SCALE = 2.0

FLOOR = {
    "solid": (226, 224, 220),
    "corridor": (246, 238, 219),
    "hall": (214, 236, 208),
    "office": (220, 232, 246),
    "labelled": (250, 226, 204),
}
WALL = (20, 20, 20)
DOOR = (150, 95, 45)
TEXT = (30, 30, 40)
MUTED = (120, 120, 120)

#: one colour per behavior, for edges and the legend
BEHAVIOR_COLOURS: dict[str, tuple[int, int, int]] = {
    "cf": (90, 90, 90),
    "ool": (31, 119, 180),
    "oor": (23, 190, 207),
    "iol": (214, 39, 40),
    "ior": (255, 127, 14),
    "chs": (44, 160, 44),
    "chl": (0, 100, 0),
    "chr": (140, 200, 60),
    "ccc": (148, 103, 189),
    "ccl": (227, 119, 194),
    "ccr": (140, 86, 75),
    "oio": (188, 189, 34),
}
NODE_COLOURS = {
    "office": (30, 60, 160),
    "hall": (20, 120, 20),
    "junction": (120, 40, 140),
    "point": (60, 60, 60),
}
LANE_OFFSET = 0.35    # m: nodes with a heading are drawn this far to the right of their heading


@lru_cache(maxsize=None)
def _font(size: int, bold: bool = False) -> ImageFont.ImageFont:
    size = max(6, int(size))
    for name in (("DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"),
                 "/usr/share/fonts/truetype/dejavu/" + ("DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf")):
        try:
            return ImageFont.truetype(name, size)
        except OSError:
            continue
    try:
        return ImageFont.load_default(size=size)
    except TypeError:  # Pillow < 10.1
        return ImageFont.load_default()


def auto_scale(plan: FloorPlan, max_side_px: int = MAX_SIDE_PX) -> float:
    """Pixels per metre: DEFAULT_SCALE, or less so that the map stays under ``max_side_px``."""
    w, h = plan.size
    return max(MIN_SCALE, min(DEFAULT_SCALE, (max_side_px - 100) / max(w, h, 1.0)))


def design_colour(design: int) -> tuple[int, int, int]:
    """A saturated colour that tells landmark designs apart (golden-ratio hue walk)."""
    hue = (design * 0.618033988749895) % 1.0
    sat = 0.55 + 0.45 * ((design * 7) % 3) / 2
    val = 0.65 + 0.35 * ((design * 5) % 2)
    r, g, b = colorsys.hsv_to_rgb(hue, sat, val)
    return (int(r * 255), int(g * 255), int(b * 255))


def _design_image(design: int, px: int) -> Image.Image | None:
    """The colleague's picture for a design, if ``sim.landmark_designs`` provides one."""
    try:
        from sim.landmark_designs import design_image  # type: ignore[import-not-found]
    except ImportError:
        return None
    try:
        img = design_image(design, px)
    except Exception:  # a drawing bug there must not stop the map
        return None
    if isinstance(img, np.ndarray):
        img = Image.fromarray(np.asarray(img, dtype=np.uint8))
    if not isinstance(img, Image.Image):
        return None
    return img.convert("RGB").resize((px, px), Image.NEAREST)


class _Canvas:
    """World-to-pixel mapping: +x right, +y up, ``top`` pixels of header above the map."""

    def __init__(self, plan: FloorPlan, scale: float, margin: int, top: int):
        self.plan, self.s, self.margin, self.top = plan, scale, margin, top
        b = plan.bounds
        self.x0, self.y1 = b.x0, b.y1
        self.map_w = int(math.ceil((b.x1 - b.x0) * scale))
        self.map_h = int(math.ceil((b.y1 - b.y0) * scale))

    def px(self, x: float, y: float) -> tuple[float, float]:
        return (self.margin + (x - self.x0) * self.s, self.top + (self.y1 - y) * self.s)


def save_map_png(plan: FloorPlan, path: str | Path, graph=None,
                 trajectory: Sequence[tuple[float, float]] | None = None,
                 scale_px_per_m: float | None = None, title: str | None = None,
                 marks: Sequence[tuple[float, float, str, bool]] | None = None) -> Path:
    """Draw ``plan`` from above and save it as PNG at ``path``; returns the path.

    ``graph``: a behavioral graph whose nodes carry ``x``/``y`` (as :func:`agent.ground_truth.behavioral_graph`
    makes them) to overlay; ``trajectory``: (x, y) points to draw as a path; ``scale_px_per_m``: pixels per
    metre (default: :func:`auto_scale`); ``marks``: (x, y, label, ok) points labelled on the path (e.g.
    where each behavior activation ended; not ok ones in red).
    """
    img = render_map(plan, graph=graph, trajectory=trajectory, scale_px_per_m=scale_px_per_m, title=title,
                     marks=marks)
    return save_png(img, path, "map picture")


def render_map(plan: FloorPlan, graph=None, trajectory: Sequence[tuple[float, float]] | None = None,
               scale_px_per_m: float | None = None, title: str | None = None,
               marks: Sequence[tuple[float, float, str, bool]] | None = None) -> Image.Image:
    """The picture :func:`save_map_png` saves, as a PIL image."""
    scale = auto_scale(plan) if scale_px_per_m is None else float(scale_px_per_m)
    if not math.isfinite(scale) or scale <= 0:
        raise BehavenavError(f"map scale must be a positive number of pixels per metre, got {scale_px_per_m!r}")
    w, h = plan.size
    if max(w, h) * scale > 4 * MAX_SIDE_PX:
        raise BehavenavError(f"map scale {scale:g} px/m would make a {max(w, h) * scale:.0f} px picture; "
                             f"use at most {4 * MAX_SIDE_PX / max(w, h):.1f} px/m")
    margin = 16
    map_w_guess = int(math.ceil(w * scale))
    # text in the header grows with the picture so that it stays readable when the picture is shrunk
    text_px = max(12, map_w_guess // 220)
    header_font = _font(text_px + 3, bold=True)
    small_font = _font(text_px)
    line_h = text_px + 8
    header_lines = _header_lines(plan, graph, title)
    legend = _legend_items(graph) if graph is not None else []
    legend_rows = _layout_legend(legend, small_font, max(map_w_guess, 388))
    top = margin + (line_h + 2) * len(header_lines) + (line_h * len(legend_rows) + 6 if legend_rows else 0) + 8
    cv = _Canvas(plan, scale, margin, top)
    width = max(cv.map_w + 2 * margin, 420)
    height = top + cv.map_h + margin + line_h + 6
    img = Image.new("RGB", (width, height), (255, 255, 255))
    _draw_floor(img, cv)
    draw = ImageDraw.Draw(img)
    _draw_walls(draw, cv)
    _draw_doors(draw, cv)
    _draw_landmarks(img, draw, cv)
    _draw_labels(draw, cv, with_graph=graph is not None)
    if graph is not None:
        _draw_graph(draw, cv, graph)
    if trajectory is not None:
        _draw_trajectory(draw, cv, trajectory)
    if marks:
        _draw_marks(draw, cv, marks, _font(max(10, text_px - 2), bold=True))
    # header: title, then the legend
    y = margin - 4
    for line in header_lines:
        draw.text((margin, y), line, fill=TEXT, font=header_font)
        y += line_h + 2
    sw = 2 * text_px
    for row in legend_rows:
        x = margin
        for behavior, label, item_w in row:
            colour = BEHAVIOR_COLOURS[behavior]
            mid = y + line_h // 2
            draw.line([(x, mid), (x + sw - 2, mid)], fill=colour, width=max(3, text_px // 4))
            _arrow_head(draw, (x + sw // 2, mid), (x + sw, mid), colour, text_px * 0.6)
            draw.text((x + sw + 6, mid), label, fill=TEXT, font=small_font, anchor="lm")
            x += item_w
        y += line_h
    _draw_scale_bar(draw, cv, height - line_h // 2 - 4, small_font)
    return img


# ------------------------------------------------------------------------------------------------
# pieces
# ------------------------------------------------------------------------------------------------

def _count(n: int, word: str) -> str:
    return f"{n} {word}" + ("" if n == 1 else "s")


def _header_lines(plan: FloorPlan, graph, title: str | None) -> list[str]:
    w, h = plan.size
    line = title or (f"seed {plan.seed}: {_count(len(plan.offices), 'office')}, "
                     f"{_count(len(plan.corridors), 'corridor')}, {_count(len(plan.junctions), 'junction')}, "
                     f"{_count(len(plan.halls), 'hall')}, {w:.0f} m x {h:.0f} m   (north is up)")
    lines = [line]
    if graph is not None:
        lines.append(f"behavioral graph: {graph.number_of_nodes()} nodes, {graph.number_of_edges()} edges")
    return lines


def _legend_items(graph) -> list[tuple[str, str]]:
    present = {b for _, _, b in graph.edges(data="behavior")}
    return [(b, f"{b}  {DESCRIPTIONS[b]}") for b in BEHAVIORS if b in present]


def _layout_legend(items, font, width: int) -> list[list[tuple[str, str, int]]]:
    rows: list[list[tuple[str, str, int]]] = []
    row: list[tuple[str, str, int]] = []
    used = 0
    sw = 2 * int(font.size)
    for behavior, label in items:
        item_w = sw + 6 + int(font.getlength(label)) + int(font.size * 1.5)
        if row and used + item_w > width:
            rows.append(row)
            row, used = [], 0
        row.append((behavior, label, item_w))
        used += item_w
    if row:
        rows.append(row)
    return rows


def _draw_floor(img: Image.Image, cv: _Canvas) -> None:
    plan = cv.plan
    grid = plan.grid
    kinds = np.zeros(grid.shape, dtype=np.uint8)          # 0 solid, 1 corridor, 2 hall, 3 office, 4 labelled
    kinds[grid == 1] = 1
    kinds[grid >= 2] = 3
    ox, oy = plan.origin
    for hall in plan.halls:
        i0, i1 = int(round((hall.rect.x0 - ox) / CELL)), int(round((hall.rect.x1 - ox) / CELL))
        j0, j1 = int(round((hall.rect.y0 - oy) / CELL)), int(round((hall.rect.y1 - oy) / CELL))
        block = kinds[i0:i1, j0:j1]
        block[block == 1] = 2
    for k, office in enumerate(plan.offices):
        if office.label:
            kinds[grid == 2 + k] = 4
    palette = np.array([FLOOR["solid"], FLOOR["corridor"], FLOOR["hall"], FLOOR["office"], FLOOR["labelled"]],
                       dtype=np.uint8)
    rgb = palette[kinds]                       # (nx, ny, 3), i = x, j = y (north = +j)
    rgb = np.ascontiguousarray(rgb.transpose(1, 0, 2)[::-1])   # rows top-down = north first
    floor = Image.fromarray(rgb, "RGB")
    # the grid starts at plan.origin, which is also bounds.(x0, y0)
    w_px = int(round(grid.shape[0] * CELL * cv.s))
    h_px = int(round(grid.shape[1] * CELL * cv.s))
    floor = floor.resize((max(1, w_px), max(1, h_px)), Image.NEAREST)
    x, y = cv.px(ox, oy + grid.shape[1] * CELL)
    img.paste(floor, (int(round(x)), int(round(y))))


def _wall_width(cv: _Canvas) -> int:
    return max(2, int(round(0.16 * cv.s)))


def _draw_walls(draw: ImageDraw.ImageDraw, cv: _Canvas) -> None:
    width = _wall_width(cv)
    half = width / 2
    for wall in cv.plan.walls:
        (ax, ay), (bx, by) = cv.px(wall.x0, wall.y0), cv.px(wall.x1, wall.y1)
        # a rectangle so that corners join cleanly (lines with width leave notches)
        draw.rectangle([min(ax, bx) - half, min(ay, by) - half, max(ax, bx) + half - 1, max(ay, by) + half - 1],
                       fill=WALL)


def _draw_doors(draw: ImageDraw.ImageDraw, cv: _Canvas) -> None:
    """A thin brown sill across each opening and a quarter-circle swing inside the office."""
    from sim.floorplan import DOOR_WIDTH
    width = max(1, _wall_width(cv) // 3)
    for office in cv.plan.offices:
        d = office.door
        nx_, ny_ = d.normal
        tx, ty = -ny_, nx_
        a = (d.x - tx * DOOR_WIDTH / 2, d.y - ty * DOOR_WIDTH / 2)
        b = (d.x + tx * DOOR_WIDTH / 2, d.y + ty * DOOR_WIDTH / 2)
        draw.line([cv.px(*a), cv.px(*b)], fill=DOOR, width=width)
        if cv.s >= 8:
            # the leaf, open into the office, hinged at a
            hinge = a
            tip = (a[0] - nx_ * DOOR_WIDTH, a[1] - ny_ * DOOR_WIDTH)
            draw.line([cv.px(*hinge), cv.px(*tip)], fill=DOOR, width=width)
            pts = []
            for k in range(9):
                t = k / 8 * math.pi / 2
                vx = math.cos(t) * tx - math.sin(t) * nx_
                vy = math.cos(t) * ty - math.sin(t) * ny_
                pts.append(cv.px(hinge[0] + vx * DOOR_WIDTH, hinge[1] + vy * DOOR_WIDTH))
            draw.line(pts, fill=(190, 150, 110), width=1)


def _draw_landmarks(img: Image.Image, draw: ImageDraw.ImageDraw, cv: _Canvas) -> None:
    """Each picture as a small square standing against its wall, on the side it faces (a picture is
    edge-on from above, so the square shows its design rather than its thickness)."""
    for lm in cv.plan.landmarks:
        side = max(4, int(round(lm.size * cv.s)))
        nx_, ny_ = lm.normal
        half_m = (side / cv.s) / 2
        px, py = cv.px(lm.x + nx_ * half_m, lm.y + ny_ * half_m)
        x0, y0 = int(round(px - side / 2)), int(round(py - side / 2))
        box = [x0, y0, x0 + side - 1, y0 + side - 1]
        picture = _design_image(lm.design, side) if side >= 8 else None
        if picture is not None:
            img.paste(picture, (x0, y0))
            draw.rectangle(box, outline=(0, 0, 0))
        else:
            draw.rectangle(box, fill=design_colour(lm.design), outline=(0, 0, 0))


def _text_centred(draw, xy, text, font, fill=TEXT, halo=True):
    x, y = xy
    w = font.getlength(text)
    bbox = font.getbbox(text)
    h = bbox[3] - bbox[1]
    pos = (x - w / 2, y - h / 2 - bbox[1])
    if halo:
        draw.text(pos, text, fill=fill, font=font, stroke_width=2, stroke_fill=(255, 255, 255))
    else:
        draw.text(pos, text, fill=fill, font=font)


def _draw_labels(draw: ImageDraw.ImageDraw, cv: _Canvas, with_graph: bool = False) -> None:
    s = cv.s
    office_font = _font(max(7, int(0.75 * s)), bold=True)
    label_font = _font(max(6, int(0.42 * s)))
    for office in cv.plan.offices:
        cx, cy = office.rect.center
        # keep the text off the door swing (and off the graph's office dot): nudge towards the back wall
        nx_, ny_ = office.door.normal
        back = 1.1 if with_graph else 0.4
        cx, cy = cx - nx_ * back, cy - ny_ * back
        if office.label:
            _text_centred(draw, cv.px(cx, cy + 0.35), office.id, office_font)
            _text_centred(draw, cv.px(cx, cy - 0.45), office.label, label_font, fill=(140, 60, 10))
        else:
            _text_centred(draw, cv.px(cx, cy), office.id, office_font)
    hall_font = _font(max(8, int(1.0 * s)), bold=True)
    for hall in cv.plan.halls:
        cx, cy = hall.rect.center
        _text_centred(draw, cv.px(cx - 2.0, cy + 2.6), hall.id, hall_font, fill=(20, 100, 20))
    small = _font(max(6, int(0.45 * s)))
    for j in cv.plan.junctions:
        _text_centred(draw, cv.px(j.x, j.y), j.id, small, fill=(110, 50, 130))
    for c in cv.plan.corridors:
        # on the centre line a little past the first end, out of the way of junction labels
        s_mid = (c.s0 + c.s1) / 2
        s_mid = s_mid if (s_mid - c.s0) % 20 else s_mid + 10
        x, y = c.point(s_mid, 0.0)
        _text_centred(draw, cv.px(x, y), c.id, small, fill=MUTED)


def _lane_xy(attrs) -> tuple[float, float] | None:
    if "x" not in attrs or "y" not in attrs:
        return None
    x, y = float(attrs["x"]), float(attrs["y"])
    heading = attrs.get("heading")
    if heading is not None:
        x += math.sin(heading) * LANE_OFFSET
        y -= math.cos(heading) * LANE_OFFSET
    return x, y


def _arrow_head(draw, a, b, colour, size: float) -> None:
    ang = math.atan2(b[1] - a[1], b[0] - a[0])
    p1 = (b[0] - size * math.cos(ang - 0.45), b[1] - size * math.sin(ang - 0.45))
    p2 = (b[0] - size * math.cos(ang + 0.45), b[1] - size * math.sin(ang + 0.45))
    draw.polygon([b, p1, p2], fill=colour)


def _draw_graph(draw: ImageDraw.ImageDraw, cv: _Canvas, graph) -> None:
    pos = {}
    for node, attrs in graph.nodes(data=True):
        p = _lane_xy(attrs)
        if p is not None:
            pos[node] = cv.px(*p)
    radius = max(2.0, 0.18 * cv.s)
    line_w = max(1, int(round(0.07 * cv.s)))
    head = max(5.0, 0.4 * cv.s)
    for u, v, behavior in sorted(graph.edges(data="behavior")):
        if u not in pos or v not in pos:
            continue
        colour = BEHAVIOR_COLOURS.get(behavior, (0, 0, 0))
        a, b = pos[u], pos[v]
        dx, dy = b[0] - a[0], b[1] - a[1]
        length = math.hypot(dx, dy)
        if length < 2 * radius + 1:
            continue
        # bow every edge to its right (in the image) so that u->v and v->u do not overlap
        bow = min(0.12 * length, 1.2 * cv.s) if behavior != "cf" else 0.0
        ux, uy = dx / length, dy / length
        rx, ry = -uy, ux          # image y points down: this is the right-hand side of travel
        pts = []
        for k in range(17):
            t = k / 16
            off = 4 * t * (1 - t) * bow
            pts.append((a[0] + dx * t + rx * off, a[1] + dy * t + ry * off))
        # trim the ends to the node dots
        trim_a = radius / length
        trim_b = (radius + 1) / length
        pts = [p for k, p in enumerate(pts) if trim_a <= k / 16 <= 1 - trim_b] or [pts[0], pts[-1]]
        end = (b[0] - ux * radius - rx * 0, b[1] - uy * radius)
        if bow:
            # tangent at t=1 of the bowed curve: direction (d - 4*bow*r)
            tx_, ty_ = dx - 4 * bow * rx, dy - 4 * bow * ry
            tl = math.hypot(tx_, ty_)
            end = (b[0] - tx_ / tl * radius, b[1] - ty_ / tl * radius)
            start_head = (end[0] - tx_ / tl * head, end[1] - ty_ / tl * head)
        else:
            start_head = (end[0] - ux * head, end[1] - uy * head)
        draw.line(pts[:-1] + [start_head], fill=colour, width=line_w, joint="curve")
        _arrow_head(draw, start_head, end, colour, head)
    id_font = _font(max(7, int(0.38 * cv.s)))
    for node, p in pos.items():
        attrs = graph.nodes[node]
        kind = attrs.get("kind", "point")
        colour = NODE_COLOURS.get(kind, (60, 60, 60))
        r = radius * (1.4 if kind in ("office", "hall", "junction") else 1.0)
        draw.ellipse([p[0] - r, p[1] - r, p[0] + r, p[1] + r], fill=colour, outline=(255, 255, 255))
        if kind == "office":
            continue   # the room label already says which office it is
        # the id goes on the outer side of the node's lane (right of its heading), so that the two
        # directions of one corridor put their ids on opposite sides
        heading = attrs.get("heading")
        if heading is None:
            xy, anchor = (p[0] + r + 1, p[1] - r), "ls"
        else:
            ox, oy = math.sin(heading), math.cos(heading)     # right of heading, in image coordinates
            xy = (p[0] + ox * (r + 2), p[1] + oy * (r + 2))
            if abs(ox) >= abs(oy):
                anchor = "lm" if ox > 0 else "rm"
            else:
                anchor = "mt" if oy > 0 else "mb"
        draw.text(xy, str(node), fill=colour, font=id_font, anchor=anchor,
                  stroke_width=1, stroke_fill=(255, 255, 255))


def _draw_trajectory(draw: ImageDraw.ImageDraw, cv: _Canvas, trajectory: Iterable[tuple[float, float]]) -> None:
    pts = []
    for item in trajectory:
        try:
            x, y = float(item[0]), float(item[1])
        except (TypeError, ValueError, IndexError):
            raise BehavenavError(f"trajectory points must be (x, y) pairs of numbers, got {item!r}") from None
        pts.append(cv.px(x, y))
    if not pts:
        return
    width = max(2, int(round(0.12 * cv.s)))
    colour = (200, 0, 120)
    if len(pts) > 1:
        draw.line(pts, fill=colour, width=width, joint="curve")
    r = max(4.0, 0.35 * cv.s)
    sx, sy = pts[0]
    draw.ellipse([sx - r, sy - r, sx + r, sy + r], fill=(0, 170, 0), outline=(255, 255, 255), width=2)
    ex, ey = pts[-1]
    draw.rectangle([ex - r, ey - r, ex + r, ey + r], fill=(210, 0, 0), outline=(255, 255, 255), width=2)


def _draw_marks(draw: ImageDraw.ImageDraw, cv: _Canvas, marks, font) -> None:
    r = max(2.0, 0.1 * cv.s)
    for x, y, label, ok in marks:
        px, py = cv.px(float(x), float(y))
        colour = (0, 90, 200) if ok else (220, 0, 0)
        draw.ellipse([px - r, py - r, px + r, py + r], fill=colour)
        draw.text((px + r + 1, py), str(label), fill=colour, font=font, anchor="lm",
                  stroke_width=2, stroke_fill=(255, 255, 255))


def _draw_scale_bar(draw: ImageDraw.ImageDraw, cv: _Canvas, y: int, font) -> None:
    want = max(80, cv.map_w / 10)
    metres = next(m for m in (1, 2, 5, 10, 20, 50, 100, 200, 500) if m * cv.s >= want or m == 500)
    x0 = cv.margin
    x1 = x0 + metres * cv.s
    draw.line([(x0, y), (x1, y)], fill=TEXT, width=3)
    draw.line([(x0, y - 5), (x0, y + 4)], fill=TEXT, width=2)
    draw.line([(x1, y - 5), (x1, y + 4)], fill=TEXT, width=2)
    draw.text((x1 + 8, y), f"{metres} m", fill=TEXT, font=font, anchor="lm")
