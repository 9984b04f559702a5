"""Speed of ``reebkin check`` on a real studio: the whole check, with one decoding thread and with several.

Runs :func:`reebkin.studio.check.check_studio` on child_rope (10 cameras, 1624x1224 PNG masks, its
shipped manifest) over the first ``--frames`` frames, ``--repeats`` times per thread count, and
prints the median wall time, the time per mask and the ratio to one thread (measured in the same
run); writes ``benchmarks/out/bench_check.csv``.

Usage: ``python benchmarks/bench_check.py [--frames 40] [--repeats 3]``.
"""

import argparse
import io
import sys
import time
from pathlib import Path

import numpy as np

from reebkin.atomic import write_text
from reebkin.studio import check as check_module

ROOT = Path(__file__).resolve().parents[1]
STUDIO = ROOT / ".." / "shared" / "data" / "real" / "child_rope"
MANIFEST = ROOT / "config" / "studios" / "child_rope.yaml"
OUT = Path(__file__).parent / "out" / "bench_check.csv"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    if not STUDIO.is_dir():
        sys.exit(f"{STUDIO} not found")
    frames = list(range(args.frames))
    n_masks = 10 * len(frames)
    rows = []
    for threads in sorted({1, check_module.DECODE_THREADS}):
        check_module.DECODE_THREADS = threads
        times = []
        for _ in range(args.repeats):
            start = time.perf_counter()
            problems = check_module.check_studio(STUDIO, manifest=MANIFEST, frames=frames)
            times.append(time.perf_counter() - start)
        rows.append((threads, float(np.median(times)), len(problems)))
    base = rows[0][1]
    print(f"child_rope, {len(frames)} frames x 10 cameras, median of {args.repeats}\n")
    print("| decoding threads | check s | ms per mask | ratio to 1 thread | problems |")
    print("|---:|---:|---:|---:|---:|")
    for threads, t, n in rows:
        print(f"| {threads} | {t:.2f} | {1000 * t / n_masks:.1f} | {t / base:.2f} | {n} |")
    out = io.StringIO()
    out.write("threads,seconds,ms_per_mask,problems\n")
    for threads, t, n in rows:
        out.write(f"{threads},{t:.4f},{1000 * t / n_masks:.3f},{n}\n")
    write_text(OUT, out.getvalue())


if __name__ == "__main__":
    main()
