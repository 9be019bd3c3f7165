"""``behavenav replay FILE...``: replay transcripts headless, a pass/fail line per turn.

The format is documented in :mod:`agent.transcript` (and the README).  Exit status 0 when every turn of
every file does what its transcript expects, 1 on any mismatch, 2 when a file cannot be read.
"""
from __future__ import annotations

import argparse
import tempfile
import time


def register(subparsers) -> argparse.ArgumentParser:
    p = subparsers.add_parser("replay", help="replay REPL transcripts headless and check their outcomes",
                              description=__doc__.split("\n\n")[1])
    p.add_argument("files", nargs="+", metavar="FILE", help="transcripts (e.g. transcripts/*.txt)")
    p.add_argument("--executor", choices=("auto", "vision", "expert"), default=None,
                   help="override the transcripts' executor (default: what each file says)")
    p.add_argument("--verbose", "-v", action="store_true", help="also print the REPL's output of each turn")
    p.add_argument("--out", default=None, metavar="DIR", help="where :map / :view pictures go (default: a temporary folder)")
    p.set_defaults(func=run)
    return p


def run(args: argparse.Namespace) -> int:
    from agent.transcript import load_transcript, replay
    transcripts = [load_transcript(f) for f in args.files]      # all readable before any is run
    from agent.api import one_thread
    one_thread()
    t0, passed, failed, bad_files = time.time(), 0, 0, []
    with tempfile.TemporaryDirectory(prefix="behavenav-replay-") as tmp:
        for t in transcripts:
            r = replay(t, out_dir=args.out or tmp, executor=args.executor,
                       verbose=(lambda s: print("    | " + s)) if args.verbose else None)
            passed, failed = passed + r.passed, failed + r.failed
            if r.failed:
                bad_files.append(t.source)
    files = len(transcripts)
    print(f"{passed + failed} turns in {files} transcript{'s' if files != 1 else ''}: {passed} passed, "
          f"{failed} failed ({time.time() - t0:.1f} s)" + (f"; mismatches in {', '.join(bad_files)}" if bad_files else ""))
    return 1 if failed else 0
