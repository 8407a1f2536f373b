#!/usr/bin/env python3
"""Compares two `nfp demo` (or `nfp process`) output directories: the same
.wlf bytes and the same report.json, timings aside.

    scripts/compare_demo.py BEFORE_DIR AFTER_DIR [--added KEY.PATH ...]

A refactor that must not change what the pipeline computes runs the demo
before and after and passes both directories here. What may differ between
two runs of the same binary is left out of the comparison, and nothing else:
every "seconds" value (wall-clock times), the stage list's own timings, and
capture.directory (the demo simulates into a temporary directory named with
its process id). Every other value in report.json must be equal (numbers to
the bit, as JSON prints them), and every .wlf file byte for byte. Exit status
0 when they agree, 1 with the differences listed, 2 on bad arguments.

--added names a key of report.json that the change under test adds (a dotted
path such as calibration.degradations): it must be absent before and present
after, and is then left out of the comparison; nothing else may be added.

Run both sides single-threaded (nfp process --threads 1, or `threads: 1` in
the configuration): with several threads Ceres adds the bundle adjustment's
terms in an order that depends on scheduling, so two runs of one binary
differ in the last bits from the calibration on (measured: 118 values of
report.json and the .wlf bytes, relative differences near 1e-14, between two
--threads 2 runs of the same build on one capture). Single-threaded, the
same binary gives the same bytes but for one block: with the lens ladder on
(`calibrate.lens: auto`), calibration.opencv_default (the comparison
calibration with OpenCV's default lens) still flips between two results in
the last bits (measured: 7 values, relative differences 1e-11 to 1e-8, two
--threads 1 runs of main's build on the 80-position default-rig capture);
the .wlf and every other value agree.
"""
import argparse
import json
import sys
from pathlib import Path

# Keys whose values are wall-clock times (report.json's stage list and every
# stage summary's "seconds", resample's "read_seconds").
TIMING_KEYS = {"seconds", "read_seconds"}


def strip_run_specific(value, path=()):
    """The report without the values that differ between identical runs."""
    if isinstance(value, dict):
        out = {}
        for k, v in value.items():
            if k in TIMING_KEYS or path + (k,) == ("capture", "directory"):
                continue
            out[k] = strip_run_specific(v, path + (k,))
        return out
    if isinstance(value, list):
        return [strip_run_specific(v, path + ("[]",)) for v in value]
    return value


def differences(a, b, path="report.json"):
    """Each place where a and b differ, as 'path: a != b'."""
    if type(a) is not type(b):
        return [f"{path}: {json.dumps(a)[:80]} != {json.dumps(b)[:80]}"]
    if isinstance(a, dict):
        out = []
        for k in sorted(set(a) | set(b)):
            if k not in a or k not in b:
                out.append(f"{path}.{k}: only in {'after' if k in b else 'before'}")
            else:
                out += differences(a[k], b[k], f"{path}.{k}")
        return out
    if isinstance(a, list):
        if len(a) != len(b):
            return [f"{path}: {len(a)} items != {len(b)}"]
        out = []
        for i, (x, y) in enumerate(zip(a, b)):
            out += differences(x, y, f"{path}[{i}]")
        return out
    return [] if a == b else [f"{path}: {json.dumps(a)[:80]} != {json.dumps(b)[:80]}"]


def take_added(report, dotted):
    """Removes report's key at the dotted path; False when it is not there."""
    *parents, last = dotted.split(".")
    node = report
    for k in parents:
        node = node.get(k) if isinstance(node, dict) else None
    if not isinstance(node, dict) or last not in node:
        return False
    del node[last]
    return True


def main(argv):
    parser = argparse.ArgumentParser(description=__doc__.strip().splitlines()[0])
    parser.add_argument("before", type=Path)
    parser.add_argument("after", type=Path)
    parser.add_argument("--added", action="append", default=[], metavar="KEY.PATH",
                        help="a report.json key the change adds (absent before, present after)")
    args = parser.parse_args(argv[1:])
    before, after = args.before, args.after
    problems = []
    for d in (before, after):
        if not (d / "report.json").is_file():
            print(f"{d}: no report.json", file=sys.stderr)
            return 2
    wlf = sorted(p.name for p in before.glob("*.wlf"))
    if wlf != sorted(p.name for p in after.glob("*.wlf")):
        problems.append(f".wlf files: {wlf} != {sorted(p.name for p in after.glob('*.wlf'))}")
    for name in wlf:
        if (after / name).is_file() and (before / name).read_bytes() != (after / name).read_bytes():
            problems.append(f"{name}: the bytes differ")
    reports = [json.loads((d / "report.json").read_text()) for d in (before, after)]
    for key in args.added:
        if take_added(reports[0], key):
            problems.append(f"report.json.{key}: --added, but already there before")
        if not take_added(reports[1], key):
            problems.append(f"report.json.{key}: --added, but not there after")
    problems += differences(*(strip_run_specific(r) for r in reports))
    for p in problems:
        print(p)
    added = f", {len(args.added)} added key(s) aside" if args.added else ""
    print(f"{'DIFFERENT' if problems else 'SAME'}: {len(wlf)} .wlf file(s) and report.json "
          f"(timings and capture.directory aside{added}), {before} against {after}")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
