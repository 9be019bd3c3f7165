"""Floor plans: determinism, sizes, no overlaps, doors on the right walls, landmarks, textures, errors."""
from __future__ import annotations

import itertools
from collections import Counter

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from agent.errors import BehavenavError
from agent.ground_truth import behavioral_graph
from sim.floorplan import (CELL, CORRIDOR_WIDTH, DOOR_WIDTH, HALL_HALF, MAX_OFFICES, N_WALL_TEXTURES,
                           FloorPlan, Rect, generate)

SEEDS = range(8)


def _signature(plan: FloorPlan):
    """Everything that makes a plan, in comparable form (the grid is a numpy array)."""
    return (plan.seed, plan.offices, plan.corridors, plan.junctions, plan.halls, plan.landmarks,
            plan.walls, plan.bounds, plan.origin, plan.grid.shape, plan.grid.tobytes())


def _overlap(a: Rect, b: Rect) -> bool:
    """Interiors intersect (sharing an edge is fine: neighbouring offices share a wall)."""
    return a.x0 < b.x1 and b.x0 < a.x1 and a.y0 < b.y1 and b.y0 < a.y1


def _corridor_rect(c) -> Rect:
    half = CORRIDOR_WIDTH / 2
    (xa, ya), (xb, yb) = c.point(c.s0, -half), c.point(c.s1, half)
    return Rect(min(xa, xb) - (half if c.axis == "x" else 0), min(ya, yb) - (half if c.axis == "y" else 0),
                max(xa, xb) + (half if c.axis == "x" else 0), max(ya, yb) + (half if c.axis == "y" else 0))


@pytest.fixture(scope="module")
def plans() -> list[FloorPlan]:
    return [generate(s) for s in SEEDS] + [generate(11, offices=120)]


# ---------------------------------------------------------------------------------------- determinism

@pytest.mark.parametrize("kwargs", [{}, {"offices": 40}, {"offices": 9, "halls": 0}, {"offices": 30, "halls": 3}])
def test_same_seed_same_plan(kwargs):
    assert _signature(generate(5, **kwargs)) == _signature(generate(5, **kwargs))


def test_different_seeds_different_plans():
    sigs = [_signature(generate(s)) for s in range(6)]
    for a, b in itertools.combinations(range(6), 2):
        assert sigs[a] != sigs[b], f"seeds {a} and {b} gave the same building"


def test_generation_does_not_touch_global_random_state():
    np.random.seed(123)
    before = np.random.random()
    np.random.seed(123)
    generate(4)
    assert np.random.random() == before


# ---------------------------------------------------------------------------------------- sizes

@pytest.mark.parametrize("n", [1, 2, 5, 16, 17, 33, 64, 120])
def test_exact_office_count(n):
    plan = generate(2, offices=n)
    assert len(plan.offices) == n
    assert [o.id for o in plan.offices] == [f"O{k}" for k in range(1, n + 1)]
    assert [o.number for o in plan.offices] == list(range(1, n + 1))


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), n=st.integers(1, 60))
def test_any_seed_and_size_is_well_formed(seed, n):
    plan = generate(seed, offices=n)
    assert len(plan.offices) == n
    _assert_disjoint_and_inside(plan)
    _assert_doors_on_boundaries(plan)


def test_halls_count_is_honoured():
    assert len(generate(3, offices=40, halls=0).halls) == 0
    assert len(generate(3, offices=40, halls=2).halls) == 2


def test_scales_to_120_offices():
    plan = generate(1, offices=120)
    assert len(plan.offices) == 120
    _assert_disjoint_and_inside(plan)
    _assert_doors_on_boundaries(plan)
    g = behavioral_graph(plan)
    assert sum(1 for _, k in g.nodes(data="kind") if k == "office") == 120


# ---------------------------------------------------------------------------------------- geometry

def _assert_disjoint_and_inside(plan: FloorPlan) -> None:
    b = plan.bounds
    for o in plan.offices:
        r = o.rect
        assert b.x0 <= r.x0 < r.x1 <= b.x1 and b.y0 <= r.y0 < r.y1 <= b.y1, f"{o.id} outside the bounds"
    for a, c in itertools.combinations(plan.offices, 2):
        assert not _overlap(a.rect, c.rect), f"{a.id} {a.rect} overlaps {c.id} {c.rect}"
    for o in plan.offices:
        for c in plan.corridors:
            assert not _overlap(o.rect, _corridor_rect(c)), f"{o.id} overlaps corridor {c.id}"
        for h in plan.halls:
            assert not _overlap(o.rect, h.rect), f"{o.id} overlaps hall {h.id}"
    # the raster agrees: every office owns all the cells of its rectangle
    for i, o in enumerate(plan.offices):
        area_cells = round((o.rect.x1 - o.rect.x0) * (o.rect.y1 - o.rect.y0) / CELL ** 2)
        assert int((plan.grid == 2 + i).sum()) == area_cells, f"{o.id}'s cells are not all its own"


def test_offices_disjoint_and_inside_bounds(plans):
    for plan in plans:
        _assert_disjoint_and_inside(plan)


def _assert_doors_on_boundaries(plan: FloorPlan) -> None:
    cmap = {c.id: c for c in plan.corridors}
    half = CORRIDOR_WIDTH / 2
    for i, o in enumerate(plan.offices):
        d, r = o.door, o.rect
        nx_, ny_ = d.normal
        assert abs(nx_) + abs(ny_) == 1, f"{o.id}: door normal {d.normal} is not a unit axis vector"
        # on the office's wall that faces the normal, with the whole opening inside that wall
        if nx_:
            assert d.x == (r.x1 if nx_ > 0 else r.x0), f"{o.id}: door not on its wall"
            assert r.y0 + DOOR_WIDTH / 2 <= d.y <= r.y1 - DOOR_WIDTH / 2, f"{o.id}: door runs past the corner"
        else:
            assert d.y == (r.y1 if ny_ > 0 else r.y0), f"{o.id}: door not on its wall"
            assert r.x0 + DOOR_WIDTH / 2 <= d.x <= r.x1 - DOOR_WIDTH / 2, f"{o.id}: door runs past the corner"
        # ... which is also the wall of its corridor
        c = cmap[d.corridor]
        lateral = (d.y - c.c) if c.axis == "x" else (d.x - c.c)
        along = d.x if c.axis == "x" else d.y
        assert abs(lateral) == half, f"{o.id}: door is {lateral} m from the centre of {c.id}"
        assert c.s0 <= along <= c.s1 and along == d.s, f"{o.id}: door outside the run of {c.id}"
        # the normal points from the office into the corridor
        assert plan.region_at(d.x + nx_ * 0.25, d.y + ny_ * 0.25) == 1
        assert plan.region_at(d.x - nx_ * 0.25, d.y - ny_ * 0.25) == 2 + i
        assert plan.place_type_at(d.x + nx_ * 0.25, d.y + ny_ * 0.25) == "corridor"


def test_doors_lie_on_office_corridor_boundary(plans):
    for plan in plans:
        _assert_doors_on_boundaries(plan)


def _walls_at(plan: FloorPlan, x: float, y: float) -> list:
    return [w for w in plan.walls
            if min(w.x0, w.x1) - 1e-9 <= x <= max(w.x0, w.x1) + 1e-9
            and min(w.y0, w.y1) - 1e-9 <= y <= max(w.y0, w.y1) + 1e-9]


def test_door_openings_have_no_wall_and_walls_close_the_rest(plans):
    for plan in plans:
        for o in plan.offices:
            d = o.door
            assert not _walls_at(plan, d.x, d.y), f"{o.id}: a wall blocks the door at ({d.x}, {d.y})"
            # the office's corners are walled
            assert _walls_at(plan, o.rect.x0 + 0.25, o.rect.y0), f"{o.id}: no wall at its south-west corner"


def test_walls_are_axis_aligned_and_separate_regions(plans):
    for plan in plans:
        for w in plan.walls:
            assert (w.x0 == w.x1) != (w.y0 == w.y1), f"wall {w} is not an axis-aligned segment"
            mx, my = (w.x0 + w.x1) / 2, (w.y0 + w.y1) / 2
            e = CELL / 2
            sides = ((mx - e, my), (mx + e, my)) if w.x0 == w.x1 else ((mx, my - e), (mx, my + e))
            assert plan.region_at(*sides[0]) != plan.region_at(*sides[1]), f"wall {w} has the same region on both sides"


def test_halls_are_halls(plans):
    for plan in plans:
        for h in plan.halls:
            cx, cy = h.rect.center
            assert plan.place_type_at(cx, cy) == "hall"
            assert h.rect.x1 - h.rect.x0 == 2 * HALL_HALF
            assert len(h.exits) >= 3, f"{h.id} has only {len(h.exits)} exits"


# ---------------------------------------------------------------------------------------- landmarks

def test_landmark_designs_unique_within_a_map(plans):
    for plan in plans:
        designs = [lm.design for lm in plan.landmarks]
        assert len(designs) == len(set(designs)), f"seed {plan.seed}: repeated designs {Counter(designs).most_common(3)}"
        assert len({lm.id for lm in plan.landmarks}) == len(plan.landmarks)


def test_a_landmark_for_every_office_hall_mouth_and_junction_arrival(plans):
    for plan in plans:
        g = behavioral_graph(plan)
        wanted = {n for n, k in g.nodes(data="kind") if k in ("office", "hall", "junction")}
        have = {lm.place for lm in plan.landmarks}
        assert wanted <= have, f"seed {plan.seed}: places without a picture: {sorted(wanted - have)[:10]}"
        assert have <= set(g.nodes), f"seed {plan.seed}: pictures of unknown places: {sorted(have - set(g.nodes))[:10]}"


def test_landmarks_hang_on_a_wall_facing_open_floor(plans):
    for plan in plans:
        for lm in plan.landmarks:
            nx_, ny_ = lm.normal
            front = plan.region_at(lm.x + nx_ * 0.3, lm.y + ny_ * 0.3)
            behind = plan.region_at(lm.x - nx_ * 0.3, lm.y - ny_ * 0.3)
            assert front != 0, f"picture {lm.id} of {lm.place} faces into solid wall"
            assert behind != front, f"picture {lm.id} of {lm.place} is not on a wall"


# ---------------------------------------------------------------------------------------- textures

def test_some_wall_textures_repeat(plans):
    for plan in plans:
        counts = Counter(w.texture for w in plan.walls)
        assert set(counts) <= set(range(N_WALL_TEXTURES))
        assert max(counts.values()) >= 2, "no texture is reused"
    assert len(set().union(*({w.texture for w in p.walls} for p in plans))) >= 2, "only one texture anywhere"


# ---------------------------------------------------------------------------------------- errors

@pytest.mark.parametrize("kwargs", [
    {"offices": 0}, {"offices": -3}, {"offices": 2.5}, {"offices": "16"}, {"offices": True},
    {"offices": MAX_OFFICES + 1}, {"halls": -1}, {"halls": 1.5}, {"seed": -1}, {"seed": "x"},
    {"halls": True},
    {"seed": False},
])
def test_bad_sizes_raise_behavenav_error(kwargs):
    with pytest.raises(BehavenavError) as err:
        generate(**kwargs)
    assert str(err.value)
