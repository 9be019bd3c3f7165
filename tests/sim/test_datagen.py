"""Dataset generation: labels agree with what the World shows and does, manifests add up, shards are
byte-identical whatever the worker count (processes or Ray) and after an interrupted or damaged run is
resumed, and bad input gives one clear line with exit status 2."""
from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from agent.cli import main
from agent.errors import BehavenavError
from agent.vocabulary import BEHAVIORS, PLACE_TYPES
from sim.datagen import (KINDS, MANIFEST, DatagenConfig, generate_dataset, gray_of, render, shard_tasks)
from sim.dataset import load, load_shard, read_manifest, shard_paths
from sim.episodes import subgoal_one_hot
from sim.floorplan import generate
from sim.world import World

REPO = Path(__file__).resolve().parents[2]
# tiny: 8-office buildings, one cf episode (~20 steps, ~65 frames) per shard, 3 shards over 2 buildings
TINY = DatagenConfig(behaviors=("cf",), episodes=3, seed=5, maps=2, offices=8, shard_episodes=1)
TINY_ARGS = ["--behavior", "cf", "--episodes", "3", "--seed", "5", "--maps", "2", "--offices", "8",
             "--shard-episodes", "1", "--quiet"]


def _bytes(folder: Path) -> dict[str, bytes]:
    return {p.name: p.read_bytes() for p in sorted(folder.glob("*.npz"))}


@pytest.fixture(scope="module")
def fresh(tmp_path_factory) -> Path:
    """The reference: TINY generated in this process, from scratch."""
    out = tmp_path_factory.mktemp("fresh")
    generate_dataset(TINY, out, workers=1, progress=False)
    return out


# ------------------------------------------------------------------------------------------ labels

def test_one_render_gives_the_worlds_gray_image_and_landmarks():
    plan = generate(3, 8)
    lm = plan.landmarks[0]
    with World(plan) as w:
        # stand in front of the first picture, looking at it
        x, y = lm.x + lm.normal[0] * 1.0, lm.y + lm.normal[1] * 1.0
        pose = (x, y, math.atan2(-lm.normal[1], -lm.normal[0]))
        rgb, seg = render(w, pose)
        assert np.array_equal(gray_of(rgb), w.camera_gray())
        seen = {lid: int((seg == body).sum()) for lid, body in w.landmark_bodies.items() if (seg == body).any()}
        assert seen == w.visible_landmarks() and lm.id in seen


def test_frames_are_labelled_consistently(fresh):
    cfg = TINY
    plans = {s: generate(s, cfg.offices) for s in {t.building for t in shard_tasks(cfg)}}
    for path in shard_paths(fresh):
        z = load_shard(path)
        n = len(z["gray"])
        assert n > 0 and z["gray"].shape == (n, 120, 160) and z["gray"].dtype == np.uint8
        assert set(np.unique(z["kind"])) == {0, 1, 2}, "expert, jitter and recovery frames all present"
        assert (z["behavior"] == BEHAVIORS.index("cf")).all()
        assert np.array_equal(z["subgoal"], np.tile(subgoal_one_hot("cf"), (n, 1)).astype(np.float32))
        plan = plans[int(z["building"][0])]
        for i in range(n):
            x, y, _ = z["pose"][i]
            assert PLACE_TYPES[z["place_type"][i]] == plan.place_type_at(float(x), float(y))
            if z["landmark"][i] >= 0:
                lm = plan.landmarks[int(z["landmark"][i])]
                assert z["landmark_place"][i] == lm.place
                x0, y0, x1, y1 = z["landmark_box"][i]
                assert 0 <= x0 < x1 <= 160 and 0 <= y0 < y1 <= 120
                assert 0 < z["landmark_pixels"][i] <= (x1 - x0) * (y1 - y0)
            else:
                assert z["landmark_place"][i] == "" and (z["landmark_box"][i] == -1).all()
        # RGB rows are the frames they claim to be
        for i in np.flatnonzero(z["rgb_index"] >= 0):
            assert np.array_equal(gray_of(z["rgb"][z["rgb_index"][i]]), z["gray"][i])
        assert len(z["rgb"]) == (z["rgb_index"] >= 0).sum() < n
        expert = z["kind"] == 0
        steps = z["step"][expert]
        assert np.array_equal(steps, np.arange(len(steps))), "one expert frame per control step"
        ex_pose = {int(s): z["pose"][i] for i, s in zip(np.flatnonzero(expert), steps)}
        for i in np.flatnonzero(~expert):
            p0, p = ex_pose[int(z["step"][i])], z["pose"][i]
            dyaw = (p[2] - p0[2] + math.pi) % (2 * math.pi) - math.pi
            if z["kind"][i] == 1:    # jitter: same spot, +-5 degrees
                assert np.allclose(p[:2], p0[:2]) and abs(abs(dyaw) - math.radians(5)) < 1e-4
            else:                    # recovery: sideways <= 0.4 m, <= 25 degrees, collision-free
                along = (p[0] - p0[0]) * math.cos(p0[2]) + (p[1] - p0[1]) * math.sin(p0[2])
                assert abs(along) < 1e-4 and math.dist(p[:2], p0[:2]) <= 0.4 + 1e-4
                assert abs(dyaw) <= math.radians(25) + 1e-4


def test_expert_commands_replayed_in_the_world_reproduce_the_recorded_poses(fresh):
    z = load_shard(shard_paths(fresh)[0])
    expert = z["kind"] == 0
    poses, cmds = z["pose"][expert].astype(float), z["cmd"][expert].astype(float)
    with World(generate(int(z["building"][0]), TINY.offices)) as w:
        w.reset_robot(*poses[0])
        for k in range(len(poses) - 1):
            w.step(*cmds[k])
            assert np.allclose(w.pose()[:2], poses[k + 1][:2], atol=1e-3)
            assert abs((w.pose()[2] - poses[k + 1][2] + math.pi) % (2 * math.pi) - math.pi) < 1e-3


def test_manifest_counts_and_stats_match_the_shards(fresh):
    m = read_manifest(fresh)
    data = load(fresh, fields=("gray", "cmd", "kind"))
    n = len(data["gray"])
    assert m["complete"] and m["frames"] == n == m["behaviors"]["cf"] == sum(s["frames"] for s in m["shards"])
    assert m["episodes"] == 3 and len(m["shards"]) == 3 and m["version"] == 1
    assert m["kinds"] == {k: int((data["kind"] == i).sum()) for i, k in enumerate(KINDS)}
    assert m["maps"] == [0, 1] and m["offices"] == 8 and m["seed"] == 5
    g = data["gray"].astype(np.float64)
    assert m["stats"]["gray"]["mean"] == pytest.approx(g.mean(), rel=1e-9)
    assert m["stats"]["gray"]["std"] == pytest.approx(g.std(), rel=1e-6)
    assert m["stats"]["cmd"]["mean"] == pytest.approx(data["cmd"].astype(np.float64).mean(0).tolist(), abs=1e-6)
    assert m["stats"]["cmd"]["std"] == pytest.approx(data["cmd"].astype(np.float64).std(0).tolist(), abs=1e-5)
    assert {s["file"]: s["bytes"] for s in m["shards"]} == {p.name: p.stat().st_size for p in fresh.glob("*.npz")}


# ------------------------------------------------------------------------------------------ determinism, resume

def test_two_workers_then_resume_after_damage_give_the_fresh_bytes(fresh, tmp_path):
    out = tmp_path / "two"
    generate_dataset(TINY, out, workers=2, progress=False)
    assert _bytes(out) == _bytes(fresh)
    # damage: a shard deleted, another truncated (as if killed mid-copy), a leftover temporary file
    names = sorted(_bytes(out))
    (out / names[0]).unlink()
    (out / names[1]).write_bytes((out / names[1]).read_bytes()[:1000])
    (out / f".{names[0]}.tmp").write_bytes(b"partial")
    untouched = (out / names[2]).stat().st_mtime_ns
    m = generate_dataset(TINY, out, workers=1, progress=False)
    assert _bytes(out) == _bytes(fresh)
    assert (out / names[2]).stat().st_mtime_ns == untouched, "a finished shard is not redone"
    assert not list(out.glob(".*.tmp"))
    assert m["frames"] == read_manifest(fresh)["frames"] and m["complete"]


def test_other_parameters_in_the_same_folder_need_overwrite(fresh, tmp_path):
    out = tmp_path / "d"
    small = DatagenConfig(behaviors=("cf",), episodes=1, seed=5, maps=2, offices=8, shard_episodes=1)
    generate_dataset(small, out, progress=False)
    (out / "notes.txt").write_text("mine")
    other = DatagenConfig(behaviors=("cf",), episodes=1, seed=6, maps=2, offices=8, shard_episodes=1)
    with pytest.raises(BehavenavError, match="other parameters.*seed: 5 there, 6 now"):
        generate_dataset(other, out, progress=False)
    m = generate_dataset(other, out, overwrite=True, progress=False)
    assert m["seed"] == 6 and (out / "notes.txt").read_text() == "mine"
    assert [p.name for p in out.glob("*.npz")] == ["cf-00000.npz"]


def test_interrupted_cli_run_keeps_finished_shards_and_resumes(fresh, tmp_path):
    out = tmp_path / "int"
    cmd = [sys.executable, "-m", "agent.cli", "datagen", *TINY_ARGS, "--out", str(out), "--workers", "2"]
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(cmd, cwd=REPO, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline:
        man = out / MANIFEST
        if man.exists() and json.loads(man.read_text())["shards"]:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    kept = read_manifest(out)
    assert proc.returncode in (0, 130), err
    print("datagen exit status after SIGINT:", proc.returncode, err[-300:])
    if proc.returncode == 130:   # (it may, rarely, finish before the signal lands)
        assert "Traceback" not in err and "rerun the same command to resume" in err
        assert 1 <= len(kept["shards"]) < 3 and not kept["complete"]
    assert all(_bytes(out)[s["file"]] == _bytes(fresh)[s["file"]] for s in kept["shards"])
    assert main(["datagen", *TINY_ARGS, "--out", str(out), "--workers", "1"]) == 0
    assert _bytes(out) == _bytes(fresh)


def test_ray_local_cluster_gives_the_same_shards(fresh, tmp_path):
    ray = pytest.importorskip("ray", reason="Ray is not installed (pip install ray): --ray is untested")
    out = tmp_path / "ray"
    try:
        generate_dataset(TINY, out, workers=1, ray_address="local", progress=False)
    finally:
        ray.shutdown()
    assert _bytes(out) == _bytes(fresh)
    assert read_manifest(out)["frames"] == read_manifest(fresh)["frames"]


# ------------------------------------------------------------------------------------------ CLI

def test_show_prints_a_summary_and_writes_a_contact_sheet(fresh, capsys):
    from PIL import Image
    assert main(["datagen", "--show", str(fresh)]) == 0
    out = capsys.readouterr().out
    frames = read_manifest(fresh)["frames"]
    row = next(line.split() for line in out.splitlines() if line.startswith("cf "))
    assert "complete, 3/3 shards" in out and row[:3] == ["cf", "3", str(frames)]
    with Image.open(fresh / "contact_sheet.png") as im:
        assert im.width > 6 * 320 and im.height > 240


@pytest.mark.parametrize("argv, message", [
    (["--behavior", "fly", "--episodes", "1", "--out", "{tmp}/x"], "unknown behavior 'fly'; known behaviors: ool oor cf"),
    (["--behavior", "cf", "--episodes", "0", "--out", "{tmp}/x"], "--episodes must be a whole number >= 1"),
    (["--behavior", "cf", "--episodes", "2", "--workers", "0", "--out", "{tmp}/x"], "--workers must be"),
    (["--behavior", "cf", "--episodes", "2", "--shard-episodes", "-1", "--out", "{tmp}/x"], "--shard-episodes must be"),
    (["--behavior", "cf", "--episodes", "2", "--offices", "0", "--out", "{tmp}/x"], "--offices must be"),
    (["--behavior", "cf", "--episodes", "x", "--out", "{tmp}/x"], "invalid int value: 'x'"),
    (["--behavior", "cf", "--episodes", "1", "--out", "{tmp}/afile/sub"], "cannot write to --out"),
    (["--behavior", "cf", "--episodes", "1", "--out", "{tmp}/afile"], "is a file, expected a folder"),
    (["--behavior", "cf", "--episodes", "1"], "give --behavior, --episodes and --out"),
    (["--show", "{tmp}"], "not a datagen dataset: no manifest.json"),
    (["--perception", "--maps", "1", "--sibling-share", "1.5", "--out", "{tmp}/x"], "--sibling-share must be from 0 to 1, got 1.5"),
    (["--perception", "--maps", "1", "--sibling-share", "nan", "--out", "{tmp}/x"], "--sibling-share must be from 0 to 1"),
    (["--perception", "--maps", "1", "--edge-views", "-1", "--out", "{tmp}/x"], "--edge-views must be >= 0, got -1"),
])
def test_bad_input_is_one_clear_line_and_exit_2(argv, message, tmp_path, capsys):
    (tmp_path / "afile").write_text("")
    argv = ["datagen"] + [a.replace("{tmp}", str(tmp_path)) for a in argv]
    try:
        code = main(argv)
    except SystemExit as exc:       # argparse's own errors
        code = exc.code
    err = capsys.readouterr().err.strip()
    assert code == 2 and message in err and len(err.splitlines()) == 1 and "Traceback" not in err, err
    assert not (tmp_path / "x").exists() or not list((tmp_path / "x").iterdir())
