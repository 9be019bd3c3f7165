"""Seeded random office buildings: offices, corridors, junctions, halls, doors and landmark pictures.

A building grows as a random connected graph on a coarse square lattice (spacing ``LATTICE`` metres).
Lattice edges become corridor stretches; lattice nodes become corners, T or X junctions, or halls
(open squares with exits); offices hang off both sides of each stretch with a door onto the corridor.
Offices keep ``MARGIN`` metres away from every lattice node, which is what guarantees that no two
things overlap, at any size.  Everything is on a 0.5 m grid so that walls can be found by rasterising.

Conventions used everywhere downstream:

* A corridor ``Ck`` is a maximal straight run; its two traversal directions are ``r`` (towards +x for
  east-west corridors, towards +y for north-south ones) and ``l`` (the other way).
* Sides of junctions and halls are compass letters ``n e s w``; +y is north.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from agent.errors import BehavenavError

LATTICE = 20.0          # distance between lattice nodes (m)
CORRIDOR_WIDTH = 2.0    # free width of corridors and junctions (m)
HALL_HALF = 4.0         # halls are 8 m x 8 m squares
MARGIN = 5.0            # offices start this far from any lattice node
OFFICE_WIDTH = 3.0      # along the corridor
OFFICE_DEPTH = 4.0      # away from the corridor
DOOR_WIDTH = 1.0
SLOTS_PER_SIDE = 3      # office slots per side of one lattice stretch
CELL = 0.5              # rasterisation grid (every coordinate above is a multiple of it)
WALL_THICKNESS = 0.1
WALL_HEIGHT = 2.5
N_WALL_TEXTURES = 5     # few textures, reused on purpose: the paper's failure analysis depends on it
LANDMARK_POOL = 1024    # procedurally drawn picture designs (see sim/landmark_designs.py)
LANDMARK_SIZE = 0.6     # square pictures, metres
HALL_LANDMARK_SIZE = 1.2  # hall pictures hang on the far wall, ~8 m away: bigger so they stay legible
LANDMARK_Z = 1.0        # height of a picture's centre (m)
MAX_OFFICES = 400       # landmark designs, not geometry, set this bound (about 2.3 pictures per office)

SIDES = ("n", "e", "s", "w")
SIDE_VEC = {"n": (0, 1), "e": (1, 0), "s": (0, -1), "w": (-1, 0)}
OPPOSITE = {"n": "s", "s": "n", "e": "w", "w": "e"}
LABELS = ("kitchen", "bathroom", "meeting room", "printer room", "library", "lab")


@dataclass(frozen=True)
class Rect:
    x0: float
    y0: float
    x1: float
    y1: float

    @property
    def center(self) -> tuple[float, float]:
        return ((self.x0 + self.x1) / 2, (self.y0 + self.y1) / 2)

    def contains(self, x: float, y: float) -> bool:
        return self.x0 <= x <= self.x1 and self.y0 <= y <= self.y1


@dataclass(frozen=True)
class Door:
    """An opening in an office's corridor wall.  ``normal`` points out of the office."""
    x: float
    y: float
    normal: tuple[int, int]
    corridor: str
    s: float  # position along the corridor axis


@dataclass(frozen=True)
class Office:
    id: str          # "O3"
    number: int
    rect: Rect
    door: Door
    label: str | None = None   # e.g. "kitchen": a name people may use instead of "office 3"

    @property
    def name(self) -> str:
        return f"Office-{self.number}"


@dataclass(frozen=True)
class Corridor:
    """A straight run.  ``axis`` is "x" or "y"; ``c`` the centre line's other coordinate;
    ``s0 < s1`` the lattice coordinates of its two ends; ``ends`` what lies there, each
    ``(kind, id)`` with kind "junction", "hall" or "dead_end" (id None)."""
    id: str
    axis: str
    c: float
    s0: float
    s1: float
    ends: tuple[tuple[str, str | None], tuple[str, str | None]]
    texture: int

    def point(self, s: float, lateral: float = 0.0) -> tuple[float, float]:
        """World (x, y) at axis position ``s`` and ``lateral`` offset (+ = left of direction r)."""
        return (s, self.c + lateral) if self.axis == "x" else (self.c - lateral, s)

    def heading(self, direction: str) -> float:
        """Yaw (rad) of travel in direction ``r`` or ``l``."""
        base = 0.0 if self.axis == "x" else math.pi / 2
        return base if direction == "r" else _wrap(base + math.pi)


@dataclass(frozen=True)
class Junction:
    """A corridor crossing, corner or T; ``arms`` maps a side to the corridor leaving by it."""
    id: str
    x: float
    y: float
    arms: dict[str, str]


@dataclass(frozen=True)
class Hall:
    id: str
    number: int
    rect: Rect
    exits: dict[str, str]   # side -> corridor id

    @property
    def name(self) -> str:
        return f"Hall-{self.number}"


@dataclass(frozen=True)
class Landmark:
    """A picture on a wall.  ``place`` is the graph node it identifies; ``normal`` the way it faces."""
    id: int
    design: int
    place: str
    x: float
    y: float
    z: float
    normal: tuple[int, int]
    size: float = LANDMARK_SIZE


@dataclass(frozen=True)
class Wall:
    """An axis-aligned wall centred on the segment (x0, y0)-(x1, y1)."""
    x0: float
    y0: float
    x1: float
    y1: float
    texture: int


@dataclass
class FloorPlan:
    seed: int
    offices: list[Office]
    corridors: list[Corridor]
    junctions: list[Junction]
    halls: list[Hall]
    landmarks: list[Landmark]
    walls: list[Wall]
    bounds: Rect
    grid: np.ndarray = field(repr=False)   # region id per CELL: 0 solid, 1 circulation, 2+i office i
    origin: tuple[float, float] = (0.0, 0.0)

    def office(self, oid: str) -> Office:
        return self._index()[oid]

    def corridor(self, cid: str) -> Corridor:
        return self._index()[cid]

    def _index(self) -> dict:
        if not hasattr(self, "_idx"):
            self._idx = {o.id: o for o in self.offices}
            self._idx.update({c.id: c for c in self.corridors})
            self._idx.update({j.id: j for j in self.junctions})
            self._idx.update({h.id: h for h in self.halls})
        return self._idx

    @property
    def size(self) -> tuple[float, float]:
        return (self.bounds.x1 - self.bounds.x0, self.bounds.y1 - self.bounds.y0)

    def region_at(self, x: float, y: float) -> int:
        """0 solid, 1 corridor/junction/hall, 2+i inside office i."""
        i = int(math.floor((x - self.origin[0]) / CELL))
        j = int(math.floor((y - self.origin[1]) / CELL))
        if 0 <= i < self.grid.shape[0] and 0 <= j < self.grid.shape[1]:
            return int(self.grid[i, j])
        return 0

    def place_type_at(self, x: float, y: float) -> str | None:
        """"office", "hall", "corridor" (junctions count as corridor) or None in a wall."""
        r = self.region_at(x, y)
        if r >= 2:
            return "office"
        if r == 1:
            return "hall" if any(h.rect.contains(x, y) for h in self.halls) else "corridor"
        return None


def _wrap(a: float) -> float:
    return (a + math.pi) % (2 * math.pi) - math.pi


# --------------------------------------------------------------------------------------------
# generation
# --------------------------------------------------------------------------------------------

def generate(seed: int = 0, offices: int = 16, halls: int | None = None) -> FloorPlan:
    """A random building with exactly ``offices`` offices; same seed and sizes, same building.

    ``halls`` defaults to one hall per 16 offices (at least one when the layout has a place for it).
    """
    if not isinstance(offices, int) or isinstance(offices, bool) or offices < 1:
        raise BehavenavError(f"offices must be a whole number >= 1, got {offices!r}")
    if offices > MAX_OFFICES:
        raise BehavenavError(f"offices must be at most {MAX_OFFICES} (each place needs its own one of "
                             f"{LANDMARK_POOL} landmark designs), got {offices}")
    if halls is not None and (not isinstance(halls, int) or isinstance(halls, bool) or halls < 0):
        raise BehavenavError(f"halls must be a whole number >= 0, got {halls!r}")
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise BehavenavError(f"seed must be a whole number >= 0, got {seed!r}")
    rng = np.random.default_rng(seed)
    nodes, edges = _grow_lattice(rng, offices)
    degree = {n: 0 for n in nodes}
    for a, b in edges:
        degree[a] += 1
        degree[b] += 1
    hall_nodes = _pick_halls(rng, nodes, degree, offices, halls)
    nodes, edges = _open_halls(nodes, edges, hall_nodes)
    degree = {n: 0 for n in nodes}
    for a, b in edges:
        degree[a] += 1
        degree[b] += 1
    corridors, node_arms = _corridors(rng, nodes, edges, degree, hall_nodes)
    cmap = {c.id: c for c in corridors}
    office_list = _offices(rng, edges, corridors, offices)
    junction_list, hall_list = _junctions_and_halls(nodes, node_arms, degree, hall_nodes, cmap)
    corridors = [_with_ends(c, junction_list, hall_list) for c in corridors]
    grid, origin, bounds = _rasterise(edges, hall_nodes, office_list, degree)
    walls = _walls(grid, origin, office_list, corridors, rng)
    plan = FloorPlan(seed, office_list, corridors, junction_list, hall_list, [], walls, bounds, grid, origin)
    plan.landmarks = _landmarks(rng, plan)
    return plan


def _grow_lattice(rng: np.random.Generator, offices: int) -> tuple[list[tuple[int, int]], list[tuple[tuple[int, int], tuple[int, int]]]]:
    """A random connected set of lattice stretches with enough office slots (75% of them used)."""
    capacity = 2 * SLOTS_PER_SIDE
    n_edges = max(2, math.ceil(offices / (0.75 * capacity)))
    nodes = [(0, 0)]
    node_set = {(0, 0)}
    edges: list[tuple[tuple[int, int], tuple[int, int]]] = []
    edge_set: set[frozenset] = set()
    while len(edges) < n_edges:
        # prefer extending compactly: candidate moves from existing nodes to lattice neighbours
        cands = []
        for n in nodes:
            for dx, dy in ((1, 0), (-1, 0), (0, 1), (0, -1)):
                m = (n[0] + dx, n[1] + dy)
                if frozenset((n, m)) in edge_set:
                    continue
                closes_loop = m in node_set
                if closes_loop and len(edges) < 4:
                    continue
                cands.append((n, m, closes_loop))
        weights = np.array([0.35 if loop else 1.0 / (1 + abs(m[0]) + abs(m[1])) ** 0.5 for _, m, loop in cands])
        a, b, _ = cands[rng.choice(len(cands), p=weights / weights.sum())]
        edges.append((min(a, b), max(a, b)))
        edge_set.add(frozenset((a, b)))
        if b not in node_set:
            nodes.append(b)
            node_set.add(b)
    return sorted(nodes), sorted(edges)


def _pick_halls(rng, nodes, degree, offices: int, halls: int | None) -> set:
    cands = [n for n in nodes if degree[n] >= 2]
    want = max(1, round(offices / 16)) if halls is None else halls
    want = min(want, len(cands))
    if want == 0:
        return set()
    # prefer nodes where several corridors meet: chs/chl/chr all need three exits or more
    w = np.array([degree[n] ** 2 for n in cands], dtype=float)
    idx = rng.choice(len(cands), size=want, replace=False, p=w / w.sum())
    return {cands[i] for i in idx}


def _open_halls(nodes, edges, hall_nodes):
    """Give every hall at least three exits (left, right and straight on from some entrance)."""
    nodes, edges = list(nodes), list(edges)
    for h in sorted(hall_nodes):
        linked = {b if a == h else a for a, b in edges if h in (a, b)}
        for dx, dy in ((0, 1), (1, 0), (0, -1), (-1, 0)):
            if len(linked) >= 3:
                break
            m = (h[0] + dx, h[1] + dy)
            if m in linked or m in hall_nodes:
                continue
            edges.append((min(h, m), max(h, m)))
            linked.add(m)
            if m not in nodes:
                nodes.append(m)
    return sorted(nodes), sorted(edges)


def _lattice_xy(n: tuple[int, int]) -> tuple[float, float]:
    return (n[0] * LATTICE, n[1] * LATTICE)


def _corridors(rng, nodes, edges, degree, hall_nodes):
    """Merge collinear stretches through plain pass-through nodes into corridors C1, C2, ..."""
    adj: dict[tuple[int, int], dict[str, tuple[int, int]]] = {n: {} for n in nodes}
    for a, b in edges:
        d = "e" if b[0] > a[0] else "n"
        adj[a][d] = b
        adj[b][OPPOSITE[d]] = a

    def passthrough(n) -> bool:
        return n not in hall_nodes and set(adj[n]) in ({"e", "w"}, {"n", "s"})

    corridors: list[Corridor] = []
    node_arms: dict[tuple[int, int], dict[str, str]] = {n: {} for n in nodes}
    done: set[frozenset] = set()
    for a, b in edges:
        if frozenset((a, b)) in done:
            continue
        d = "e" if b[0] > a[0] else "n"
        back = OPPOSITE[d]
        start = a
        while passthrough(start) and back in adj[start]:
            start = adj[start][back]
        chain = [start]
        while d in adj[chain[-1]] and (len(chain) == 1 or passthrough(chain[-1])):
            nxt = adj[chain[-1]][d]
            done.add(frozenset((chain[-1], nxt)))
            chain.append(nxt)
        cid = f"C{len(corridors) + 1}"
        axis = "x" if d == "e" else "y"
        c = _lattice_xy(chain[0])[1] if axis == "x" else _lattice_xy(chain[0])[0]
        s0 = _lattice_xy(chain[0])[0 if axis == "x" else 1]
        s1 = _lattice_xy(chain[-1])[0 if axis == "x" else 1]
        corridors.append(Corridor(cid, axis, c, s0, s1, (("dead_end", None), ("dead_end", None)),
                                  int(rng.integers(N_WALL_TEXTURES))))
        node_arms[chain[0]][d] = cid
        node_arms[chain[-1]][back] = cid
        for mid in chain[1:-1]:
            node_arms[mid][d] = cid
            node_arms[mid][back] = cid
    return corridors, node_arms


def _junctions_and_halls(nodes, node_arms, degree, hall_nodes, cmap):
    junctions: list[Junction] = []
    halls: list[Hall] = []
    for n in nodes:
        arms = node_arms[n]
        x, y = _lattice_xy(n)
        if n in hall_nodes:
            h = len(halls) + 1
            halls.append(Hall(f"H{h}", h, Rect(x - HALL_HALF, y - HALL_HALF, x + HALL_HALF, y + HALL_HALF), dict(arms)))
        elif len(arms) >= 2 and not (set(arms) in ({"e", "w"}, {"n", "s"}) and len(set(arms.values())) == 1):
            junctions.append(Junction(f"J{len(junctions) + 1}", x, y, dict(arms)))
    return junctions, halls


def _with_ends(c: Corridor, junctions: list[Junction], halls: list[Hall]) -> Corridor:
    ends = []
    for s in (c.s0, c.s1):
        x, y = c.point(s)
        end: tuple[str, str | None] = ("dead_end", None)
        for j in junctions:
            if (j.x, j.y) == (x, y):
                end = ("junction", j.id)
        for h in halls:
            if h.rect.center == (x, y):
                end = ("hall", h.id)
        ends.append(end)
    return Corridor(c.id, c.axis, c.c, c.s0, c.s1, (ends[0], ends[1]), c.texture)


def _offices(rng, edges, corridors: list[Corridor], n_offices: int) -> list[Office]:
    """Choose ``n_offices`` of the office slots along every stretch and give each a door."""
    slots = []
    for a, b in edges:
        ax, ay = _lattice_xy(a)
        bx, by = _lattice_xy(b)
        axis = "x" if ay == by else "y"
        c = ay if axis == "x" else ax
        s_lo = (ax if axis == "x" else ay) + MARGIN
        corridor = next(k for k in corridors if k.axis == axis and k.c == c and k.s0 <= s_lo <= k.s1)
        for side in (+1, -1):   # +1: left of direction r, -1: right of it
            offset = CELL * int(rng.integers(0, 3))
            for k in range(SLOTS_PER_SIDE):
                slots.append((corridor, side, s_lo + offset + k * OFFICE_WIDTH))
    if len(slots) < n_offices:  # cannot happen with the 75% rule; keep the error explicit anyway
        raise BehavenavError(f"layout has only {len(slots)} office slots for {n_offices} offices")
    chosen = sorted(rng.choice(len(slots), size=n_offices, replace=False))
    result = []
    labels = list(LABELS)
    rng.shuffle(labels)
    n_labels = min(len(labels), n_offices // 6)
    label_of = {int(i): labels[k] for k, i in enumerate(rng.choice(n_offices, size=n_labels, replace=False))} if n_labels else {}
    for number, i in enumerate(chosen, 1):
        corridor, side, s = slots[i]
        door_s = s + CELL * int(rng.integers(2, 5))        # door centre 1.0, 1.5 or 2.0 m into the office
        half = CORRIDOR_WIDTH / 2
        lat0, lat1 = sorted((side * half, side * (half + OFFICE_DEPTH)))
        (xa, ya), (xb, yb) = corridor.point(s, lat0), corridor.point(s + OFFICE_WIDTH, lat1)
        rect = Rect(min(xa, xb), min(ya, yb), max(xa, xb), max(ya, yb))
        dx, dy = corridor.point(door_s, side * half)
        nx_, ny_ = corridor.point(0, -side)
        ox, oy = corridor.point(0, 0)
        normal = (int(round(nx_ - ox)), int(round(ny_ - oy)))
        result.append(Office(f"O{number}", number, rect, Door(dx, dy, normal, corridor.id, door_s),
                             label_of.get(number - 1)))
    return result


def _rasterise(edges, hall_nodes, offices: list[Office], degree):
    """Region grid: 0 solid, 1 circulation (corridors, junctions, halls), 2+i office i."""
    half = CORRIDOR_WIDTH / 2
    rects_c: list[Rect] = []
    for a, b in edges:
        (ax, ay), (bx, by) = _lattice_xy(a), _lattice_xy(b)
        rects_c.append(Rect(min(ax, bx) - half, min(ay, by) - half, max(ax, bx) + half, max(ay, by) + half))
    for n in hall_nodes:
        x, y = _lattice_xy(n)
        rects_c.append(Rect(x - HALL_HALF, y - HALL_HALF, x + HALL_HALF, y + HALL_HALF))
    all_rects = rects_c + [o.rect for o in offices]
    x0 = min(r.x0 for r in all_rects) - 2 * CELL
    y0 = min(r.y0 for r in all_rects) - 2 * CELL
    x1 = max(r.x1 for r in all_rects) + 2 * CELL
    y1 = max(r.y1 for r in all_rects) + 2 * CELL
    nx_, ny_ = int(round((x1 - x0) / CELL)), int(round((y1 - y0) / CELL))
    grid = np.zeros((nx_, ny_), dtype=np.int32)

    def fill(r: Rect, value: int) -> None:
        i0, i1 = int(round((r.x0 - x0) / CELL)), int(round((r.x1 - x0) / CELL))
        j0, j1 = int(round((r.y0 - y0) / CELL)), int(round((r.y1 - y0) / CELL))
        grid[i0:i1, j0:j1] = value

    for r in rects_c:
        fill(r, 1)
    for i, o in enumerate(offices):
        fill(o.rect, 2 + i)
    return grid, (x0, y0), Rect(x0, y0, x1, y1)


def _walls(grid: np.ndarray, origin, offices: list[Office], corridors: list[Corridor], rng) -> list[Wall]:
    """Walls on every cell edge between two different regions, except door openings; collinear runs merged."""
    x0, y0 = origin
    doors: set[tuple[str, int, int]] = set()   # ("v", i, j): edge between cell (i-1,j) and (i,j); ("h", i, j)
    for o in offices:
        d = o.door
        if d.normal[0] != 0:   # door in a vertical wall (x = const)
            i = int(round((d.x - x0) / CELL))
            for j in range(int(round((d.y - DOOR_WIDTH / 2 - y0) / CELL)), int(round((d.y + DOOR_WIDTH / 2 - y0) / CELL))):
                doors.add(("v", i, j))
        else:
            j = int(round((d.y - y0) / CELL))
            for i in range(int(round((d.x - DOOR_WIDTH / 2 - x0) / CELL)), int(round((d.x + DOOR_WIDTH / 2 - x0) / CELL))):
                doors.add(("h", i, j))
    tex_of_office = {2 + i: int(rng.integers(N_WALL_TEXTURES)) for i in range(len(offices))}

    def texture(a: int, b: int, x: float, y: float) -> int:
        """Office walls take the office's texture; other walls that of the nearest corridor."""
        region = max(a, b)
        if region >= 2:
            return tex_of_office[region]
        return min(corridors, key=lambda c: _distance_to_corridor(c, x, y)).texture

    walls: list[Wall] = []
    nx_, ny_ = grid.shape
    # vertical edges: between (i-1, j) and (i, j), line x = x0 + i*CELL
    for i in range(1, nx_):
        run_start, run_tex = None, None
        for j in range(ny_ + 1):
            on = j < ny_ and grid[i - 1, j] != grid[i, j] and ("v", i, j) not in doors
            tex = texture(int(grid[i - 1, j]), int(grid[i, j]), x0 + i * CELL, y0 + j * CELL) if on else None
            if run_start is not None and (not on or tex != run_tex):
                x = x0 + i * CELL
                walls.append(Wall(x, y0 + run_start * CELL, x, y0 + j * CELL, run_tex))
                run_start = None
            if on and run_start is None:
                run_start, run_tex = j, tex
    for j in range(1, ny_):
        run_start, run_tex = None, None
        for i in range(nx_ + 1):
            on = i < nx_ and grid[i, j - 1] != grid[i, j] and ("h", i, j) not in doors
            tex = texture(int(grid[i, j - 1]), int(grid[i, j]), x0 + i * CELL, y0 + j * CELL) if on else None
            if run_start is not None and (not on or tex != run_tex):
                y = y0 + j * CELL
                walls.append(Wall(x0 + run_start * CELL, y, x0 + i * CELL, y, run_tex))
                run_start = None
            if on and run_start is None:
                run_start, run_tex = i, tex
    return walls


def _distance_to_corridor(c: Corridor, x: float, y: float) -> float:
    s, lat = (x, y - c.c) if c.axis == "x" else (y, x - c.c)
    return abs(lat) + max(0.0, c.s0 - s, s - c.s1)


def _landmarks(rng, plan: FloorPlan) -> list[Landmark]:
    """One picture per semantic place: each office (beside its door, facing the corridor), each hall
    mouth (on the far wall, facing the robot that enters), and each junction arrival."""
    from sim.places import hall_mouth_id, junction_arrival_id  # naming lives with the graph nodes

    specs: list[tuple[str, float, float, tuple[int, int], float]] = []
    half = CORRIDOR_WIDTH / 2
    off = WALL_THICKNESS / 2 + 0.01
    for o in plan.offices:
        d = o.door
        nx_, ny_ = d.normal
        tx, ty = -ny_, nx_            # along the wall
        # put the picture on the side of the door where the office wall is longer
        lo = (d.x - o.rect.x0, d.y - o.rect.y0)[0 if tx else 1]
        hi = (o.rect.x1 - d.x, o.rect.y1 - d.y)[0 if tx else 1]
        sign = (1 if hi >= lo else -1) * (1 if (tx + ty) > 0 else -1)
        shift = DOOR_WIDTH / 2 + 0.05 + LANDMARK_SIZE / 2
        specs.append((o.id, d.x + tx * sign * shift + nx_ * off, d.y + ty * sign * shift + ny_ * off, (nx_, ny_),
                      LANDMARK_SIZE))
    for h in plan.halls:
        cx, cy = h.rect.center
        for side in h.exits:
            far = OPPOSITE[side]
            fx, fy = SIDE_VEC[far]
            rx, ry = fy, -fx            # the robot's right when it heads towards `far`
            lateral = 0.0 if far not in h.exits else half + 0.2 + HALL_LANDMARK_SIZE / 2
            x = cx + fx * (HALL_HALF - off) + rx * lateral
            y = cy + fy * (HALL_HALF - off) + ry * lateral
            specs.append((hall_mouth_id(h.id, side), x, y, (-fx, -fy), HALL_LANDMARK_SIZE))
    for j in plan.junctions:
        for side in j.arms:
            hx, hy = -SIDE_VEC[side][0], -SIDE_VEC[side][1]     # heading of a robot arriving by `side`
            ahead = "n" if (hx, hy) == (0, 1) else "s" if (hx, hy) == (0, -1) else "e" if hx > 0 else "w"
            if ahead not in j.arms:      # a wall faces the arriving robot
                x, y, normal = j.x + hx * (half - off), j.y + hy * (half - off), (-hx, -hy)
            else:                        # corridor continues: the right-hand wall just before the junction
                rx, ry = hy, -hx
                x = j.x - hx * (half + 1.5) + rx * (half - off)
                y = j.y - hy * (half + 1.5) + ry * (half - off)
                normal = (-rx, -ry)
            specs.append((junction_arrival_id(j.id, side), x, y, normal, LANDMARK_SIZE))
    if len(specs) > LANDMARK_POOL:
        raise BehavenavError(
            f"this building needs {len(specs)} landmark pictures but the pool has {LANDMARK_POOL} designs; "
            f"use fewer offices (at most about {LANDMARK_POOL * 16 // 30})")
    designs = rng.choice(LANDMARK_POOL, size=len(specs), replace=False)
    return [Landmark(i, int(designs[i]), place, x, y, max(LANDMARK_Z, size / 2 + 0.3), normal, size)
            for i, (place, x, y, normal, size) in enumerate(specs)]
