"""Perception at run time: network shapes, the memory's scoring (softmax with the unknown score in
training, hard max at run time), memory files, weight-file errors, and the shipped models on a building."""
from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from agent.errors import BehavenavError
from agent.perception import Detection, LandmarkDetector, LandmarkMemory, PlaceDetector, downsample_place_input
from agent.perception_models import (LMPD_ARCH, PD_ARCH, LandmarkNet, PlaceNet, build, grid_shape, hard_max,
                                     picture_blob, pooled_descriptor)
from agent.vocabulary import PLACE_TYPES
from agent.weights import save_weights, shipped
from sim.landmark_designs import design_image
from sim.robot import IMAGE_HEIGHT, IMAGE_WIDTH

H, W = IMAGE_HEIGHT, IMAGE_WIDTH


def _scene(design: int | None, x: int = 64, y: int = 48, size: int = 32) -> np.ndarray:
    """A plain gray 'wall' with one picture pasted at (x, y)."""
    img = np.full((H, W, 3), 150, np.uint8)
    img[H // 2:] = 110   # a floor
    if design is not None:
        img[y:y + size, x:x + size] = design_image(design, size)
    return img


@pytest.fixture(scope="module")
def random_weights(tmp_path_factory):
    d = tmp_path_factory.mktemp("w")
    torch.manual_seed(0)
    pd = save_weights(d / "pd.pt", "pd", PD_ARCH, PlaceNet(**PD_ARCH).state_dict(), {})
    torch.manual_seed(1)
    lm = save_weights(d / "lmpd.pt", "lmpd", LMPD_ARCH, LandmarkNet(**LMPD_ARCH).state_dict(), {})
    return pd, lm


# ---------------------------------------------------------------------------------------- shapes
def test_place_net_shapes():
    net = PlaceNet(**PD_ARCH).eval()
    assert net(torch.rand(2, 1, H, W) * 255).shape == (2, len(PLACE_TYPES))
    rgb = build("pd", {**PD_ARCH, "channels": 3, "height_px": H // 2, "width_px": W // 2}).eval()
    assert rgb(torch.rand(1, 3, H // 2, W // 2) * 255).shape == (1, 3)


def test_landmark_net_shapes():
    net = LandmarkNet(**LMPD_ARCH).eval()
    rows, cols = grid_shape(H, W)
    assert (rows, cols) == net.grid == (8, 10)
    desc, obj = net.regions(torch.rand(2, 3, H, W) * 255)
    assert desc.shape == (2, rows * cols, LMPD_ARCH["features"]) and obj.shape == (2, rows * cols)
    q, k = net.queries(desc, obj), net.keys(desc[:, 0])
    assert q.shape == (2, rows * cols, LMPD_ARCH["embed"]) and k.shape == (2, LMPD_ARCH["embed"])
    # weighted pooling: each region's unit query times sigmoid(objectness); the paper's plain sum: unit
    assert torch.allclose(q.norm(dim=-1), torch.sigmoid(obj), atol=1e-5)
    plain = build("lmpd", {**LMPD_ARCH, "pool": "sum"})
    assert torch.allclose(plain.queries(desc).norm(dim=-1), torch.ones(2, rows * cols), atol=1e-5)


def _receptive_width(net: LandmarkNet) -> int:
    """Pixel columns that move the descriptor of the region in the middle of the grid."""
    net.eval()
    x = (torch.rand(1, 3, H, W) * 255).requires_grad_(True)
    desc, _ = net.regions(x)
    rows, cols = net.grid
    desc[0, (rows // 2) * cols + cols // 2].abs().sum().backward()
    return int((x.grad.abs().sum(dim=(0, 1, 2)) > 0).sum())


def test_context_layers_widen_what_a_region_sees_on_the_same_grid():
    torch.manual_seed(0)
    plain = LandmarkNet(**{**LMPD_ARCH, "context": ()})
    wide = build("lmpd", {**LMPD_ARCH, "context": [2, 4]})          # as a weight file stores it
    assert wide.grid == plain.grid
    assert wide.regions(torch.rand(1, 3, H, W) * 255)[0].shape == plain.regions(torch.rand(1, 3, H, W) * 255)[0].shape
    narrow_px, wide_px = _receptive_width(plain), _receptive_width(wide)
    assert narrow_px <= 70 and wide_px == W                           # 63 px without, the whole width with


def test_place_input_gray_and_rgb_agree():
    rgb = np.random.default_rng(0).integers(0, 256, (H, W, 3), dtype=np.uint8)
    import cv2
    gray = cv2.cvtColor(rgb, cv2.COLOR_RGB2GRAY)
    a, b = downsample_place_input(rgb, 1, (H // 2, W // 2)), downsample_place_input(gray, 1, (H // 2, W // 2))
    assert a.shape == (1, 1, H // 2, W // 2) and np.array_equal(a, b)
    assert math.isclose(float(a[0, 0, 0, 0]), float(gray[:2, :2].astype(float).mean()))


def test_place_input_at_full_size_and_a_size_that_does_not_divide():
    gray = np.random.default_rng(1).integers(0, 256, (H, W), dtype=np.uint8)
    full = downsample_place_input(gray, 1, (H, W))
    assert full.shape == (1, 1, H, W) and np.array_equal(full[0, 0], gray.astype(np.float32))
    with pytest.raises(BehavenavError, match="whole fraction"):
        downsample_place_input(gray, 1, (50, 80))


def test_picture_blob_is_the_connected_picture_around_the_seed():
    grid = (4, 5)
    prob = np.zeros(20)
    prob[[0, 1, 6]] = 0.9          # one picture: (0,0) (0,1) and (1,1), diagonal neighbours count
    prob[[4, 9]] = 0.8             # another, in the last column
    prob[12] = 0.3                 # not a picture
    assert np.nonzero(picture_blob(prob, 1, grid))[0].tolist() == [0, 1, 6]
    assert np.nonzero(picture_blob(prob, 9, grid))[0].tolist() == [4, 9]
    assert np.nonzero(picture_blob(prob, 12, grid))[0].tolist() == [12]      # below: the seed alone


def test_pooled_descriptor_is_the_weighted_mean_over_the_mask():
    d = torch.tensor([[[1.0, 0.0], [0.0, 1.0], [5.0, 5.0]]])
    w = torch.tensor([[0.75, 0.25, 1.0]])
    m = torch.tensor([[True, True, False]])
    assert pooled_descriptor(d, w, m).tolist() == [[0.75, 0.25]]


def test_bad_images_are_clear_errors(random_weights):
    pd = PlaceDetector(random_weights[0])
    with pytest.raises(BehavenavError, match="expected"):
        pd.predict(np.zeros((60, 80), np.uint8))
    with pytest.raises(BehavenavError, match="uint8"):
        pd.predict(np.zeros((H, W), np.float32))
    mem = LandmarkMemory(LandmarkDetector(random_weights[1]))
    with pytest.raises(BehavenavError, match="RGB"):
        mem.write("O1", np.zeros((H, W), np.uint8))     # the memory needs colour


# ---------------------------------------------------------------------------------------- scoring
def test_scores_sum_over_regions_and_average_slots():
    net = LandmarkNet(**{**LMPD_ARCH, "pool": "weighted"})     # the paper's sum (mean: see below)
    g = torch.Generator().manual_seed(0)
    q = torch.nn.functional.normalize(torch.randn(3, 80, 8, generator=g), dim=-1)
    k = torch.nn.functional.normalize(torch.randn(5, 8, generator=g), dim=-1)
    slot = torch.tensor([0, 0, 1, 2, 2])
    alpha = net.scores(q, k, slot, 3)
    scale = float(net.log_scale.detach().exp())
    for b in range(3):
        for i in range(3):
            js = [j for j in range(5) if slot[j] == i]
            want = scale * sum(float((q[b, l] @ k[j])) for l in range(80) for j in js) / len(js)
            assert math.isclose(float(alpha[b, i].detach()), want, rel_tol=1e-4, abs_tol=1e-4)


def test_mean_pooling_scores_a_picture_alike_whatever_its_size():
    from agent.perception_models import MEAN_EPS
    net = LandmarkNet(**{**LMPD_ARCH, "pool": "mean"})
    key = torch.nn.functional.normalize(torch.ones(1, 8), dim=-1)
    scale = float(net.log_scale.detach().exp())

    def picture(regions: int, weight: float = 0.99) -> torch.Tensor:
        q = torch.zeros(1, 80, 8)
        q[0, :regions] = key[0] * weight          # `regions` regions show the picture, the rest nothing
        return q

    far, near = (float(net.scores(picture(n), key, torch.tensor([0]), 1)[0, 0].detach()) for n in (1, 20))
    assert math.isclose(near, scale * 19.8 / (19.8 + MEAN_EPS), rel_tol=1e-5)
    assert math.isclose(far, scale * 0.99 / (0.99 + MEAN_EPS), rel_tol=1e-5)
    assert near / far < 1.3                              # the plain weighted sum: 20 times
    summed = LandmarkNet(**{**LMPD_ARCH, "pool": "weighted"})
    s_far, s_near = (float(summed.scores(picture(n), key, torch.tensor([0]), 1)[0, 0].detach()) for n in (1, 20))
    assert math.isclose(s_near / s_far, 20.0, rel_tol=1e-5)
    # no picture-like region at all: ~0, not noise divided by noise
    assert abs(float(net.scores(picture(80, 1e-4), key, torch.tensor([0]), 1)[0, 0].detach())) < 0.05 * scale


def test_training_softmax_has_a_constant_unknown_score_and_run_time_is_a_hard_max():
    net = LandmarkNet(**LMPD_ARCH)
    with torch.no_grad():
        net.unknown.fill_(2.0)
    alpha = torch.tensor([[5.0, 1.0], [0.5, 1.5], [2.5, 2.4]])
    logits = net.logits(alpha)
    assert logits.shape == (3, 3) and torch.all(logits[:, -1] == 2.0)
    p = logits.softmax(1)
    # the paper's p(PL_i) = e^a_i / (sum_k e^a_k + e^a_unk): the unknown place always keeps some mass
    assert torch.allclose(p[:, :2], alpha.exp() / (alpha.exp().sum(1, keepdim=True) + math.exp(2.0)))
    assert torch.all(p[:, -1] > 0) and torch.allclose(p.sum(1), torch.ones(3))
    # run time: a hard decision, none where no place beats the unknown score
    idx, best = hard_max(alpha, 2.0)
    assert idx.tolist() == [0, -1, 0] and best.tolist() == [5.0, 1.5, 2.5]
    assert hard_max(torch.zeros(2, 0), 0.0)[0].tolist() == [-1, -1]
    # and training pushes the probability of the true class up through both alpha and the unknown score
    loss = torch.nn.functional.cross_entropy(net.logits(alpha.requires_grad_()), torch.tensor([0, 2, 1]))
    loss.backward()
    assert net.unknown.grad is not None and net.unknown.grad.abs() > 0


def test_memory_detect_is_the_hard_max_of_the_paper_scores(random_weights):
    """Mechanics with a random net (recognition itself needs training: see the shipped-model tests)."""
    det = LandmarkDetector(random_weights[1])
    mem = LandmarkMemory(det)
    mem.write("O1", _scene(3, 64, 48), boxes=[(64, 48, 96, 80)])
    mem.write("O2", np.stack([_scene(500, 64, 48), _scene(500, 32, 16)]), boxes=[(64, 48, 96, 80), (32, 16, 64, 48)])
    assert len(mem) == 2 and mem.slots == 3 and mem.places == ["O1", "O2"]
    img = _scene(3, 32, 48)
    # the scores by hand: keys at the box's region, queries at every region, cosines summed over
    # regions and averaged over each place's slots, times the trained scale
    net = det.net
    with torch.no_grad():
        d, o = net.regions(torch.from_numpy(np.stack([_scene(3, 64, 48), _scene(500, 64, 48), _scene(500, 32, 16), img]))
                           .permute(0, 3, 1, 2).float())
        # cells are 15 x 16 px: the box (64, 48)-(96, 80) most overlaps row 4 (60-75), column 4 (first
        # of two equal ones); (32, 16)-(64, 48) row 2, column 2; each key pools the picture's blob there
        prob = torch.sigmoid(o[:3])
        masks = torch.from_numpy(np.stack([picture_blob(p_, r, net.grid)
                                           for p_, r in zip(prob.numpy(), [4 * 10 + 4, 4 * 10 + 4, 2 * 10 + 2])]))
        k = net.keys(pooled_descriptor(d[:3], prob, masks))
        q = torch.nn.functional.normalize(net.query(d[3]), dim=-1) * torch.sigmoid(o[3])[:, None]
        cos = (q @ k.T).sum(0)
        if net.pool == "mean":        # the default: divided by the regions' summed weights
            from agent.perception_models import MEAN_EPS
            cos = cos / (float(torch.sigmoid(o[3]).sum()) + MEAN_EPS)
        want = [float(cos[0]), float(cos[1:].mean())]
        want = [w * float(net.log_scale.exp()) for w in want]
    s = mem.scores(img)
    assert set(s) == {"O1", "O2", "<unknown>"}
    assert [s["O1"], s["O2"]] == pytest.approx(want, rel=1e-4, abs=1e-4)
    best = max(("O1", "O2"), key=s.get)
    det.unknown_score = min(s["O1"], s["O2"]) - 1.0
    assert mem.detect(img) == Detection(best, pytest.approx(s[best], rel=1e-4))
    det.unknown_score = max(s["O1"], s["O2"]) + 1.0
    got = mem.detect(img)
    assert got.place is None and got.score == pytest.approx(s[best], rel=1e-4)


def test_empty_memory_detects_nothing(random_weights):
    mem = LandmarkMemory(LandmarkDetector(random_weights[1]))
    assert mem.detect(_scene(3)).place is None
    with pytest.raises(BehavenavError, match="place"):
        mem.write("", _scene(3))


def test_keys_copied_under_another_name_score_as_the_written_ones(random_weights):
    """A memory built from another's keys (a tour's memory under the explorer's picture names)
    scores each image as the memory the keys came from, without rendering views again."""
    det = LandmarkDetector(random_weights[1])
    tour = LandmarkMemory(det)
    tour.write("O1", np.stack([_scene(3, 64, 48), _scene(3, 32, 32)]))
    tour.write("H1s", _scene(77, 48, 48))
    renamed = LandmarkMemory(det)
    renamed.add_keys("L2", tour.keys_of("H1s"))
    renamed.add_keys("L1", tour.keys_of("O1"))
    assert renamed.places == ["L2", "L1"] and renamed.slots == 3 and tour.keys_of("O1").shape[0] == 2
    img = _scene(77, 16, 64)
    a, b = tour.scores(img), renamed.scores(img)
    assert [b["L1"], b["L2"]] == pytest.approx([a["O1"], a["H1s"]], rel=1e-5)
    with pytest.raises(BehavenavError, match="'O9' is not in this memory"):
        tour.keys_of("O9")
    with pytest.raises(BehavenavError, match=r"keys for 'L3' must be \(slots, \d+\)"):
        renamed.add_keys("L3", np.zeros((2, 5), np.float32))


# ---------------------------------------------------------------------------------------- memory files
def test_memory_save_load_round_trip(random_weights, tmp_path):
    det = LandmarkDetector(random_weights[1])
    mem = LandmarkMemory(det)
    mem.write("O1", np.stack([_scene(3, 64, 48), _scene(3, 32, 32)]))
    mem.write("H1s", _scene(77, 48, 48))
    mem.write("O1", _scene(3, 80, 48))       # a place written again gets another slot
    assert mem.places == ["O1", "H1s"] and mem.slots == 4
    path = mem.save(tmp_path / "building" / "memory.npz")
    back = LandmarkMemory.load(path, det)
    assert back.places == mem.places and back.slots == 4
    img = _scene(77, 16, 64)
    assert back.scores(img) == pytest.approx(mem.scores(img))
    assert back.detect(img) == mem.detect(img)
    # written with other weights: refused, naming the file
    torch.manual_seed(5)
    other = save_weights(tmp_path / "other.pt", "lmpd", LMPD_ARCH, LandmarkNet(**LMPD_ARCH).state_dict(), {})
    with pytest.raises(BehavenavError, match="memory.npz.*other lmpd weights"):
        LandmarkMemory.load(path, LandmarkDetector(other))
    trunc = tmp_path / "trunc.npz"
    trunc.write_bytes(path.read_bytes()[:100])
    with pytest.raises(BehavenavError, match="trunc.npz"):
        LandmarkMemory.load(trunc, det)
    with pytest.raises(BehavenavError, match="nope.npz.*does not exist"):
        LandmarkMemory.load(tmp_path / "nope.npz", det)


# ---------------------------------------------------------------------------------------- weight files
@pytest.mark.parametrize("cls,model", [(PlaceDetector, "pd"), (LandmarkDetector, "lmpd")])
def test_weight_file_errors_name_the_file(cls, model, random_weights, tmp_path):
    good = random_weights[0] if model == "pd" else random_weights[1]
    with pytest.raises(BehavenavError, match=f"{tmp_path / 'missing.pt'}.*does not exist"):
        cls(tmp_path / "missing.pt")
    trunc = tmp_path / "trunc.pt"
    trunc.write_bytes(good.read_bytes()[: good.stat().st_size // 2])
    with pytest.raises(BehavenavError, match=f"{trunc}.*unreadable or truncated"):
        cls(trunc)
    # incompatible: same model name, a state of another shape
    arch = {**(PD_ARCH if model == "pd" else LMPD_ARCH), "width": 8}
    small = build(model, arch).state_dict()
    bad = save_weights(tmp_path / "bad.pt", model, PD_ARCH if model == "pd" else LMPD_ARCH, small, {})
    with pytest.raises(BehavenavError, match=f"{bad}.*does not fit"):
        cls(bad)
    # the other model's file
    other = random_weights[1] if model == "pd" else random_weights[0]
    with pytest.raises(BehavenavError, match=f"{other}.*holds model"):
        cls(other)
    # an arch this code cannot build
    odd = save_weights(tmp_path / "odd.pt", model, {"no_such_option": 1}, small, {})
    with pytest.raises(BehavenavError, match=f"{odd}"):
        cls(odd)


# ---------------------------------------------------------------------------------------- shipped models
needs_shipped = pytest.mark.skipif(not (shipped("pd").is_file() and shipped("lmpd").is_file()),
                                   reason="shipped perception weights not trained yet")


@pytest.fixture(scope="module")
def tiny_building():
    """Views of a small evaluation building whose pictures all have held-out designs."""
    from agent.train_perception import HELD_OUT_DESIGNS, perception_building, render_building_views
    from sim.splits import building_seed
    plan = perception_building(building_seed("eval", 3), "eval", offices=4)
    assert all(lm.design in HELD_OUT_DESIGNS for lm in plan.landmarks)
    return plan, render_building_views(plan, 11, place_views=6, landmark_views=3)


@needs_shipped
def test_shipped_pd_on_an_evaluation_building(tiny_building):
    _, v = tiny_building
    m = v["kind"] == 0
    pd = PlaceDetector()
    pred = pd.predict_batch(v["rgb"][m])
    assert (pred == v["place_type"][m]).mean() >= 0.8
    probs = pd.probabilities(v["rgb"][m][0])
    assert set(probs) == set(PLACE_TYPES) and math.isclose(sum(probs.values()), 1.0, rel_tol=1e-5)
    assert pd.predict(v["rgb"][m][0]) == max(probs, key=probs.get)


@needs_shipped
def test_shipped_memory_recognises_written_pictures_and_rejects_unwritten_ones(tiny_building):
    from agent.train_perception import MIN_LANDMARK_PX
    plan, v = tiny_building
    mem = LandmarkMemory()
    tour = (v["kind"] == 3)
    places = sorted(set(v["landmark_place"][tour]))
    assert len(places) >= 3
    left_out = places[:2]
    for p in places[2:]:
        mem.write(p, v["rgb"][tour & (v["landmark_place"] == p)])
    big = (v["kind"] == 1) & (v["landmark_pixels"] >= 3 * MIN_LANDMARK_PX)
    written = big & ~np.isin(v["landmark_place"], left_out)
    unwritten = big & np.isin(v["landmark_place"], left_out)
    assert written.sum() >= 5 and unwritten.sum() >= 2
    got = [d.place for d in mem.detect_batch(v["rgb"][written])]
    assert np.mean([g == t for g, t in zip(got, v["landmark_place"][written])]) >= 0.7
    # pictures that were never written: mostly "no place" (the eval measures the rate)
    assert [d.place for d in mem.detect_batch(v["rgb"][unwritten])].count(None) >= 0.5 * unwritten.sum()
    hidden = v["kind"] == 2
    assert all(d.place is None for d in mem.detect_batch(v["rgb"][hidden]))
