#!/usr/bin/env python3
"""Batch at hospital scale: `volmesh batch` over many small synthetic cases, and what it costs beyond the meshing.

    batch_bench.py --volmesh build-bench/bin/volmesh --out /tmp/batch300 [--cases 300] [--jobs 2]

Writes CASES images (label maps of two nested balls and grey-level balls, 20 to 32 voxels a side, sizes and
positions from a fixed seed) and a manifest, runs `volmesh batch --jobs JOBS -- --preset coarse` on them, then
once more (every case finished: the rerun only checks and skips), and prints:
  - the batch's wall time, and per case: the case processes' time as the batch measured it (start to exit),
    the meshing inside them (the sum of the stage times in each report.json: read, oracle, refine, ...);
  - overhead per case beyond the meshing: (wall x jobs - meshing) / cases, split into the batch's own share
    (wall x jobs - process time) / cases and the processes' share (process time - meshing) / cases (starting
    the program, parsing, writing the report and log);
  - the rerun's wall time per case (reading each input for its digest and the completion records).
Figures of one run; the machine's noise applies (run it twice and compare).
"""
import argparse
import csv
import json
import math
import os
import random
import struct
import subprocess
import sys
import time


def write_nrrd(path, size, spacing, kind, data):
    header = (f"NRRD0004\ntype: {kind}\ndimension: 3\nspace: left-posterior-superior\nsizes: {size} {size} {size}\n"
              f"space directions: ({spacing},0,0) (0,{spacing},0) (0,0,{spacing})\nspace origin: (0,0,0)\nendian: little\nencoding: raw\n\n")
    with open(path, "wb") as f:
        f.write(header.encode())
        f.write(data)


def make_cases(folder, count):
    rng = random.Random(19)
    rows = []
    for n in range(count):
        size = rng.randint(20, 32)
        c = [size / 2 + rng.uniform(-1.5, 1.5) for _ in range(3)]
        outer = rng.uniform(0.28, 0.4) * size
        name = f"case{n:04d}"
        if n % 3 == 2:  # grey level: a ball whose value falls off from its centre, meshed at 100
            values = [200 - 100 * math.dist((i, j, k), c) / outer for k in range(size) for j in range(size) for i in range(size)]
            write_nrrd(os.path.join(folder, name + ".nrrd"), size, 0.9, "float", struct.pack(f"<{len(values)}f", *values))
            rows.append((name, name + ".nrrd", "100"))
        else:  # labels 1 (outer ball) and 2 (inner ball)
            inner = outer * rng.uniform(0.35, 0.6)
            data = bytearray()
            for k in range(size):
                for j in range(size):
                    for i in range(size):
                        d = math.dist((i, j, k), c)
                        data.append(2 if d < inner else 1 if d < outer else 0)
            write_nrrd(os.path.join(folder, name + ".nrrd"), size, 0.8, "uint8", bytes(data))
            rows.append((name, name + ".nrrd", ""))
    manifest = os.path.join(folder, "cases.csv")
    with open(manifest, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["case_id", "input", "iso"])
        w.writerows(rows)
    return manifest


def run_batch(volmesh, manifest, out, jobs):
    start = time.monotonic()
    done = subprocess.run([volmesh, "batch", manifest, "--out", out, "--jobs", str(jobs), "--", "--preset", "coarse"],
                          stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    wall = time.monotonic() - start
    if done.returncode not in (0, 1):
        sys.exit(f"batch_bench: volmesh batch exited {done.returncode}:\n{done.stdout[-2000:]}")
    with open(os.path.join(out, "summary.csv")) as f:
        rows = list(csv.DictReader(f))
    return wall, rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--volmesh", required=True)
    parser.add_argument("--out", required=True)
    parser.add_argument("--cases", type=int, default=300)
    parser.add_argument("--jobs", type=int, default=2)
    args = parser.parse_args()
    inputs = os.path.join(args.out, "inputs")
    os.makedirs(inputs, exist_ok=True)
    manifest = make_cases(inputs, args.cases)
    run = os.path.join(args.out, "run")
    subprocess.run(["rm", "-rf", run], check=True)

    wall, rows = run_batch(args.volmesh, manifest, run, args.jobs)
    statuses = [r["status"] for r in rows]
    process_s = sum(float(r["seconds"]) for r in rows)
    meshing_s = 0.0
    for r in rows:
        if r["status"] != "ok":
            continue
        with open(os.path.join(run, r["case_id"], "report.json")) as f:
            meshing_s += sum(v for v in json.load(f)["seconds"].values() if v is not None)
    invalid = sum(1 for r in rows if r["status"] == "ok" and r["valid"] != "yes")
    n = len(rows)
    rerun_wall, rerun_rows = run_batch(args.volmesh, manifest, run, args.jobs)
    skipped = sum(1 for r in rerun_rows if r["status"] == "skipped")

    print(f"cases {n}: {statuses.count('ok')} ok, {statuses.count('failed')} failed, {invalid} meshes not valid; jobs {args.jobs}")
    print(f"wall {wall:.2f} s ({wall / n:.3f} s a case)")
    print(f"per case: process {process_s / n:.3f} s, meshing inside it {meshing_s / n:.3f} s")
    print(f"overhead per case beyond meshing: {(wall * args.jobs - meshing_s) / n:.3f} s "
          f"(batch {(wall * args.jobs - process_s) / n:.3f} s, process start/report {(process_s - meshing_s) / n:.3f} s)")
    print(f"rerun (all finished): wall {rerun_wall:.2f} s, {skipped} skipped, {rerun_wall / n * 1000:.1f} ms a case")


if __name__ == "__main__":
    main()
