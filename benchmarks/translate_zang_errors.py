"""Error analysis for the Zang benchmark: which kinds of misses, with examples.

    python benchmarks/translate_zang_errors.py --split train [--part tune|check|all] [--limit N]
        [--examples K] [--category NAME]

``--part`` splits by map (even map number: tune, odd: check), so rules tuned on one part can be
checked on maps they never saw.  Categories (first that applies, per goal miss):

* ``error``: no plan at all (sub-split by the kind of error message);
* ``exit``: the first behavior (which way out of the start room) differs;
* ``early`` / ``late``: our walk is a prefix of the gold walk's nodes / the gold one of ours;
* ``side``: same corridor point, other side's door (``iol`` vs ``ior``);
* ``ordinal±k``: same skeleton, the final door k cf steps off;
* ``kind``: we reached a place of a different kind than the gold goal;
* ``detour``: our walk is not a shortest path to where it ends (gold plans always are);
* ``skeleton``: turns differ somewhere in the middle;

and, across categories, whether the instruction names a numbered place ("office 3") or a kind only.
"""
from __future__ import annotations

import argparse
import collections
import json
import re
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from agent.graph import load_graph  # noqa: E402
from grammar.ground import GraphIndex  # noqa: E402
from grammar.translate import translate  # noqa: E402

DEFAULT_DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "zang"
_NAMED = re.compile(r"\b(office|room|kitchen|bathroom)[\s-]*\d+|\b[orkb]-\d+", re.I)


def load(split: str, part: str, limit, data: Path):
    rows = [json.loads(line) for line in (data / f"{split}.jsonl").read_text(encoding="utf-8").splitlines() if line]
    if part != "all":
        want = 0 if part == "tune" else 1
        rows = [r for r in rows if int(re.sub(r"\D", "", r["map"])) % 2 == want]
    return rows[:limit] if limit else rows


def category(r, out, gi: GraphIndex) -> str:
    if out["error"] is not None:
        msg = re.sub(r"'[^']*'", "'…'", out["error"])
        msg = re.sub(r"\b[A-Z]-\d+(:\d+)?\b", "X", msg)
        return "error: " + msg[:50]
    ours = [r["start"]] + [e[2] for e in out["plan"]]
    gold = r["gold_nodes"]
    beh = [e[1] for e in out["plan"]]
    if beh[:1] != r["gold_behaviors"][:1]:
        return "exit"
    if len(ours) < len(gold) and gold[:len(ours) - 1] == ours[:-1]:
        return "early"
    if len(ours) > len(gold) and ours[:len(gold) - 1] == gold[:-1]:
        return "late"
    if ours[:-1] == gold[:-1]:
        return "side"
    skel = [b for b in beh if b != "cf"]
    if skel == r["skeleton"]:
        k = sum(b == "cf" for b in beh) - sum(b == "cf" for b in r["gold_behaviors"])
        return f"ordinal{k:+d}"
    gk = gi.graph.nodes[r["goal"]].get("kind")
    ok = gi.graph.nodes[out["goal"]].get("kind") if out["goal"] in gi.graph else None
    dist = len(gi.paths_from(r["start"]).get(out["goal"], ())) if out["goal"] else None
    if dist is not None and dist < len(out["plan"]):
        return "detour"
    if gk != ok:
        return "kind"
    return "skeleton"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--split", default="train")
    ap.add_argument("--part", default="all", choices=("all", "tune", "check"))
    ap.add_argument("--limit", type=int)
    ap.add_argument("--data", type=Path, default=DEFAULT_DATA)
    ap.add_argument("--examples", type=int, default=2)
    ap.add_argument("--category", help="print all misses whose category starts with this")
    args = ap.parse_args(argv)
    rows = load(args.split, args.part, args.limit, args.data)
    maps = {m: GraphIndex(load_graph(args.data / "maps" / f"{m}.json")) for m in sorted({r["map"] for r in rows})}
    cats: dict[str, list] = collections.defaultdict(list)
    named = collections.Counter()
    exact = goal = 0
    for r in rows:
        gi = maps[r["map"]]
        out = translate(r["instruction"], gi, r["start"])
        kind = "named" if _NAMED.search(r["instruction"]) else "unnamed"
        named[kind, "n"] += 1
        exact += [e[2] for e in out["plan"]] == r["gold_nodes"][1:]
        if out["goal"] == r["goal"]:
            goal += 1
            named[kind, "ok"] += 1
            continue
        cats[category(r, out, gi)].append((r, out))
    n = len(rows)
    print(f"n={n} goal={goal / n:.1%} exact={exact / n:.1%}")
    for kind in ("named", "unnamed"):
        print(f"  {kind}: {named[kind, 'ok']}/{named[kind, 'n']} = {named[kind, 'ok'] / max(1, named[kind, 'n']):.1%}")
    for cat, items in sorted(cats.items(), key=lambda kv: -len(kv[1])):
        print(f"{len(items):5d} {100 * len(items) / n:5.1f}%  {cat}")
        k = len(items) if args.category and cat.startswith(args.category) else args.examples
        if args.category and not cat.startswith(args.category):
            k = 0
        for r, out in items[:k]:
            print(f"        {r['id']} {r['map']} {r['start']}->{r['goal']} got {out['goal']} | {r['instruction']}")
            print(f"          gold: {' '.join(r['gold_behaviors'])}")
            print(f"          ours: {' '.join(e[1] for e in out['plan'])}  {out['error'] or ''}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
