#!/usr/bin/env python3
"""volmesh against CGAL Mesh_3, side by side in one run.

Each case is meshed by volmesh on one thread and on every core this process may use, by CGAL Mesh_3
sequentially and by CGAL Mesh_3 with Parallel_tag, in alternating order, --repeat times; times are medians and volmesh/CGAL ratios the median of the per-round
ratios (this machine is noisy). Peak RSS is the whole process's (os.wait4). The meshes of the last round
are measured by the same `volmesh stats --image` (quality, validity, distance to the image's surface).
Prints a Markdown report and writes it, with every raw figure as JSON, to --out.

    python3 pipelines/bench/compare.py --build build-bench --out bench-results [--data ../shared/data]
"""
import argparse
import json
import os
import platform
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

# The paper's published counts (Oudot, Rineau, Yvinec, figures 1 and 2).
PAPER = {"paper-skull": (89245, 442542), "tanglecube": (57293, 226010)}


def anatomy_cases(data, work, bin_dir):
    """The development images of real anatomy in `data` (the atlases and the MRI), at volmesh's defaults.

    CGAL gets the criteria volmesh derives (read off a volmesh run's report) and the image as INR, the one
    format its Image_3 reads (written by `volmesh convert`); its mesh is in the INR's frame, so its
    distance to the surface is not measured (volmesh's is, in the patient frame)."""
    wanted = [("brodmann", "brodmann.nii.gz", None), ("jhu", "JHU-WhiteMatter-labels-1mm.nii.gz", None),
              ("inia19-iso80", "inia19-t1-brain.nii.gz", 80.0), ("liver-default", None, None), ("liver-fine", None, None)]
    found = []
    for name, file, iso in wanted:
        image = ROOT / "testdata/liver.inr.gz" if file is None else Path(data) / file
        if not image.exists():
            print(f"  {name}: {image} not found, skipped", file=sys.stderr)
            continue
        extra = ["--preset", "fine"] if name == "liver-fine" else []
        inr = image if image.name.endswith((".inr", ".inr.gz")) else work / f"{name}.inr"
        if inr != image and not inr.exists():
            run_measured([bin_dir / "volmesh", "convert", image, inr])
        probe = work / f"{name}-criteria.vtu"
        command = [bin_dir / "volmesh", "mesh", image] + (["--iso", iso] if iso is not None else []) + extra
        out, _, _ = run_measured(command + ["--no-pump", "--max-vertices", "9", "-o", probe, "--json"])
        c = json.loads(out)["criteria"]
        numbers = [str(c["facet_size_mm"]), str(c["facet_distance_mm"]), str(c["cell_size_mm"]), str(c["radius_edge"])]
        found.append(dict(name=name, image=image, cgal_image=inr, iso=iso, volmesh=extra, cgal=numbers, exude=True, cgal_distance=False))
    return found


def cases(images):
    skull, liver = ROOT / "testdata/skull_2.9.inr", ROOT / "testdata/liver.inr.gz"
    tangle, tangle_sizes, sphere = images / "tanglecube_128.inr", images / "tanglecube_facet_size_128.inr", images / "sphere_128.inr"
    main = [
        dict(name="skull-S", image=skull, iso=2.9, volmesh=["--facet-size", "2", "--facet-distance", "0.5", "--cell-size", "2", "--radius-edge", "2"],
             cgal=["2", "0.5", "2", "2"], exude=True),
        dict(name="liver", image=liver, iso=None, volmesh=["--facet-size", "2", "--facet-distance", "1", "--cell-size", "3", "--radius-edge", "3"],
             cgal=["2", "1", "3", "3"], exude=True),
        # Figure 2: sizing 0.09 dM on the boundary, nothing inside, B = 2; no facet distance in the paper. The
        # paper cases use the paper's rules only (no boundary-sliver rule).
        dict(name="tanglecube", image=tangle, iso=0.0,
             volmesh=["--facet-size-field", str(tangle_sizes), "--no-facet-distance", "--no-cell-size", "--radius-edge", "2",
                      "--boundary-sliver-angle", "0"],
             cgal=["0", "0", "0", "2", "--facet-size-field", str(tangle_sizes)], exude=False),
        # Figure 1: the skull with a uniform 2 mm size and B = 2, no facet distance.
        dict(name="paper-skull", image=skull, iso=2.9,
             volmesh=["--facet-size", "2", "--no-facet-distance", "--cell-size", "2", "--radius-edge", "2", "--boundary-sliver-angle", "0"],
             cgal=["2", "0", "2", "2"], exude=False),
    ]
    scaling = []
    # 0.6 mm: over 5 million tets.
    for size in (5, 2.5, 1.3, 0.85, 0.6):
        s, d = str(size), str(size / 4)
        scaling.append(dict(name=f"sphere {size} mm", image=sphere, iso=0.0, size=size,
                            volmesh=["--facet-size", s, "--facet-distance", d, "--cell-size", s, "--radius-edge", "2"], cgal=[s, d, s, "2"],
                            exude=False, parallel=False))
    return main, scaling


def run_measured(command, cpus=None):
    """Runs command (on the CPUs `cpus` only, if given); returns its stdout, wall seconds and its own peak RSS in MiB
    (wait4). Raises on failure."""
    start = time.monotonic()
    with open(os.devnull, "w") as null:
        pin = (lambda: os.sched_setaffinity(0, cpus)) if cpus else None
        process = subprocess.Popen([str(c) for c in command], stdout=subprocess.PIPE, stderr=null, text=True, preexec_fn=pin)
        out = process.stdout.read()
        _, status, usage = os.wait4(process.pid, 0)
    wall = time.monotonic() - start
    code = os.waitstatus_to_exitcode(status)
    if code != 0:
        raise RuntimeError(f"{' '.join(map(str, command))}: exit {code}")
    return out, wall, usage.ru_maxrss / 1024


# The threads of the "volmesh" runs: every core this process may use (volmesh's default).
THREADS = len(os.sched_getaffinity(0))


def mesh_volmesh(bin_dir, case, output, threads=None):
    command = [bin_dir / "volmesh", "mesh", case["image"]] + (["--iso", case["iso"]] if case["iso"] is not None else [])
    command += ["--threads", str(threads)] if threads else []
    out, wall, rss = run_measured(command + case["volmesh"] + ["-o", output, "--json"])
    report = json.loads(out)
    s = report["seconds"]
    # The post-process: pumping then perturbation (either may be off).
    post = None if s.get("pump") is None and s.get("perturb") is None else (s.get("pump") or 0) + (s.get("perturb") or 0)
    return dict(refine=s["refine"], pump=post, total=wall, rss=rss, vertices=report["vertices"], tets=report["tets"])


def mesh_cgal(bin_dir, case, output, parallel, one_core=False):
    """one_core: Parallel_tag on one CPU and refinement only (no exude): how much of its parallel mode's speed is
    its parallel refiner's own algorithm rather than the second core; its total is not comparable, so none."""
    image = case.get("cgal_image", case["image"])
    mode = ["grey", image, case["iso"]] if case["iso"] is not None else ["labels", image]
    extra = (["--exude"] if case.get("exude") and not one_core else []) + (["--parallel"] if parallel else [])
    cpus = {min(os.sched_getaffinity(0))} if one_core else None
    out, wall, rss = run_measured([bin_dir / "cgal_mesh3"] + mode + case["cgal"] + extra + ["-o", output], cpus)
    report = json.loads(out)
    return dict(refine=report["refine"]["seconds"], pump=report["exude"]["seconds"] if "exude" in report else None,
                total=None if one_core else wall, rss=rss, vertices=report["refine"]["vertices"], tets=report["refine"]["tets"])


def stats(bin_dir, case, mesh, distance=True):
    command = [bin_dir / "volmesh", "stats", mesh, "--json"]
    if distance:
        command += ["--image", case["image"]] + (["--iso", case["iso"]] if case["iso"] is not None else [])
    out, _, _ = run_measured(command)
    return json.loads(out)


def voxel_volumes(bin_dir, image):
    """Each label's voxel volume in mm3 (label: voxels x voxel volume), from `volmesh info --json`."""
    out, _, _ = run_measured([bin_dir / "volmesh", "info", image, "--json"])
    info = json.loads(out)
    voxel_mm3 = info["spacing_mm"][0] * info["spacing_mm"][1] * info["spacing_mm"][2]
    return {str(l["label"]): (l["voxels"], l["voxels"] * voxel_mm3) for l in info["labels"] if l["label"] != 0}


def volume_errors(mesh_labels, voxels):
    """Relative volume error of each label of 1,000 voxels or more (a label missing from the mesh: -1)."""
    return {label: (mesh_labels[label]["volume_mm3"] if label in mesh_labels else 0) / mm3 - 1
            for label, (count, mm3) in voxels.items() if count >= 1000}


def median(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def ratio(rounds, a, b, key):
    values = [x[key] / y[key] for x, y in zip(rounds[a], rounds[b]) if x[key] is not None and y[key]]
    return statistics.median(values) if values else None


def measure(bin_dir, case, repeat, work, with_parallel):
    tools = ["volmesh", "volmesh-1", "cgal"] + (["cgal-parallel", "cgal-parallel-1"] if with_parallel and case.get("parallel", True) else [])
    rounds = {t: [] for t in tools}
    outputs = {t: work / f"{case['name'].replace(' ', '_')}-{t}.vtu" for t in tools}
    for r in range(repeat):
        order = tools if r % 2 == 0 else list(reversed(tools))
        for tool in order:
            print(f"  {case['name']}: round {r + 1}, {tool}", file=sys.stderr, flush=True)
            if tool.startswith("volmesh"):
                rounds[tool].append(mesh_volmesh(bin_dir, case, outputs[tool], 1 if tool == "volmesh-1" else THREADS))
            else:
                rounds[tool].append(mesh_cgal(bin_dir, case, outputs[tool], tool.startswith("cgal-parallel"), tool == "cgal-parallel-1"))
    result = {"case": case["name"], "size": case.get("size"), "rounds": rounds, "tools": {}}
    voxels = voxel_volumes(bin_dir, case["image"]) if case["iso"] is None else None
    for tool in tools:
        s = stats(bin_dir, case, outputs[tool], tool.startswith("volmesh") or case.get("cgal_distance", True))
        q, check = s["quality"], s["check"]
        distance = s.get("surface_distance", {"max_mm": None, "mean_mm": None})
        result["tools"][tool] = dict(
            refine=median([x["refine"] for x in rounds[tool]]), pump=median([x["pump"] for x in rounds[tool]]),
            total=median([x["total"] for x in rounds[tool]]), rss=median([x["rss"] for x in rounds[tool]]),
            vertices=s["points"], tets=s["tets"], min_dihedral=q["min_dihedral_deg"], max_dihedral=q["max_dihedral_deg"],
            below_10=q["tets_below_10_deg"], valid=check["ok"], findings=check.get("findings", []),
            distance_max=distance["max_mm"], distance_mean=distance["mean_mm"],
            radius_ratio=q["histograms"]["radius_ratio"]["counts"],
            volume_errors=volume_errors(check["labels"], voxels) if voxels else None)
    for tool in tools[1:]:
        result["tools"][tool]["ratio"] = {k: ratio(rounds, "volmesh", tool, k) for k in ("refine", "pump", "total")}
    # The parallel mode's promise: the same mesh file, byte for byte, as on one thread.
    result["same_mesh"] = outputs["volmesh"].read_bytes() == outputs["volmesh-1"].read_bytes()
    if case.get("exude"):
        # The meshes before sliver removal: volmesh without pumping and perturbation, and pumped only; CGAL
        # without exude (both refiners are deterministic, so these are the meshes the post-processes started
        # from): each stage's share.
        def quality_of(mesh):
            q = stats(bin_dir, case, mesh)["quality"]
            return dict(min_dihedral=q["min_dihedral_deg"], max_dihedral=q["max_dihedral_deg"], below_10=q["tets_below_10_deg"],
                        radius_ratio=q["histograms"]["radius_ratio"]["counts"])
        stem = work / case["name"].replace(" ", "_")
        mesh_volmesh(bin_dir, dict(case, volmesh=case["volmesh"] + ["--no-pump", "--no-perturb"]), f"{stem}-volmesh-before.vtu")
        result["tools"]["volmesh"]["before"] = quality_of(f"{stem}-volmesh-before.vtu")
        mesh_volmesh(bin_dir, dict(case, volmesh=case["volmesh"] + ["--no-perturb"]), f"{stem}-volmesh-pumped.vtu")
        result["tools"]["volmesh"]["pumped"] = quality_of(f"{stem}-volmesh-pumped.vtu")
        mesh_cgal(bin_dir, dict(case, exude=False), f"{stem}-cgal-before.vtu", False)
        result["tools"]["cgal"]["before"] = quality_of(f"{stem}-cgal-before.vtu")
    return result


def tenths(counts):
    """A radius-ratio histogram over [0, 1/3] as percent of tets in tenths of the normalized range [0, 1]."""
    total = sum(counts) or 1
    return [sum(counts[i * len(counts) // 10:(i + 1) * len(counts) // 10]) * 100 / total for i in range(10)]


def fmt(value, digits=2):
    return "—" if value is None else f"{value:.{digits}f}"


def tool_name(tool):
    return {"volmesh": f"volmesh {THREADS} threads", "volmesh-1": "volmesh 1 thread", "cgal": "CGAL seq", "cgal-parallel": "CGAL parallel",
            "cgal-parallel-1": "CGAL parallel, 1 core, no exude"}[tool]


def markdown(results, scaling, repeat, commit):
    lines = [f"volmesh {commit} against CGAL Mesh_3 5.5.1, {time.strftime('%Y-%m-%d')}, {platform.node()}: {os.cpu_count()} cores, "
             f"{platform.processor() or platform.machine()}; medians of {repeat} alternating rounds. Ratios are volmesh / CGAL "
             f"(median of the per-round ratios; below 1: volmesh on {THREADS} threads faster). Total = the whole process: read, mesh, "
             "write. Refine tets/s: the refined mesh's tets per refine second.", ""]
    lines.append("| case | tool | refine s | post-process s | total s | refine ratio | post-process ratio | total ratio | refine tets/s | peak RSS MiB | "
                 "vertices | tets | min / max dihedral | tets < 10° | surface distance max / mean mm | valid |")
    lines.append("|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in results:
        for tool, t in r["tools"].items():
            ratios = t.get("ratio", {})
            name = tool_name(tool)
            lines.append(f"| {r['case']} | {name} | {fmt(t['refine'])} | {fmt(t['pump'])} | {fmt(t['total'])} | {fmt(ratios.get('refine'))} | "
                         f"{fmt(ratios.get('pump'))} | {fmt(ratios.get('total'))} | {t['tets'] / t['refine']:,.0f} | {t['rss']:.0f} | "
                         f"{t['vertices']:,} | {t['tets']:,} | "
                         f"{t['min_dihedral']:.2f} / {t['max_dihedral']:.2f} | {t['below_10']:,} | "
                         f"{fmt(t['distance_max'], 3)} / {fmt(t['distance_mean'], 3)} | {'yes' if t['valid'] else 'no: ' + '; '.join(t['findings'])} |")
    lines += ["", f"volmesh on {THREADS} threads against 1 thread (speed-up: the median of the per-round ratios 1 thread / {THREADS} threads; "
              "same mesh: the two .vtu files byte for byte):", "", "| case | refine speed-up | post-process speed-up | total speed-up | same mesh |",
              "|---|---|---|---|---|"]
    for r in results + scaling:
        ratios = r["tools"]["volmesh-1"]["ratio"]
        lines.append(f"| {r['case']} | {fmt(1 / ratios['refine'] if ratios['refine'] else None)} | {fmt(1 / ratios['pump'] if ratios['pump'] else None)} | "
                     f"{fmt(1 / ratios['total'] if ratios['total'] else None)} | {'yes' if r['same_mesh'] else 'NO'} |")
    lines += ["", f"Scaling (sphere of radius 40 mm, facet size = cell size, facet distance a quarter of it, B = 2; CGAL sequential):", "",
              f"| size mm | volmesh tets | volmesh 1 thread refine s | volmesh {THREADS} threads refine s | volmesh {THREADS} threads tets/s | "
              "CGAL tets | CGAL refine s | CGAL tets/s | refine ratio |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r in scaling:
        v, v1, c = r["tools"]["volmesh"], r["tools"]["volmesh-1"], r["tools"]["cgal"]
        lines.append(f"| {r['size']} | {v['tets']:,} | {fmt(v1['refine'])} | {fmt(v['refine'])} | {v['tets'] / v['refine']:,.0f} | {c['tets']:,} | "
                     f"{fmt(c['refine'])} | {c['tets'] / c['refine']:,.0f} | {fmt(c['ratio']['refine'])} |")
    lines += ["", "The paper's figures (Oudot, Rineau, Yvinec) next to ours; radius-radius ratio histograms, normalized to [0, 1] "
              "(3 r/R), percent of tets in tenths:", "",
              "| case | source | vertices | tets | radius-radius histogram (0-0.1 … 0.9-1) |", "|---|---|---|---|---|"]
    for r in results:
        if r["case"] not in PAPER:
            continue
        lines.append(f"| {r['case']} | paper | {PAPER[r['case']][0]:,} | {PAPER[r['case']][1]:,} | (figure) |")
        for tool in ("volmesh", "cgal"):
            t = r["tools"][tool]
            lines.append(f"| {r['case']} | {'volmesh' if tool == 'volmesh' else 'CGAL seq'} | {t['vertices']:,} | {t['tets']:,} | "
                         + " ".join(f"{p:.1f}" for p in tenths(t["radius_ratio"])) + " |")
    labelled = [r for r in results if r["tools"]["volmesh"].get("volume_errors")]
    if labelled:
        lines += ["", "Label volumes against the voxels' (voxel count x voxel volume), labels of 1,000 voxels or more:", "",
                  "| case | tool | labels | over 1% | over 2% | median abs. error % | largest error % (label) |", "|---|---|---|---|---|---|---|"]
        for r in labelled:
            for tool, t in r["tools"].items():
                errors = t["volume_errors"]
                worst = max(errors, key=lambda l: abs(errors[l]))
                name = tool_name(tool)
                lines.append(f"| {r['case']} | {name} | {len(errors)} | {sum(abs(e) > 0.01 for e in errors.values())} | "
                             f"{sum(abs(e) > 0.02 for e in errors.values())} | {100 * statistics.median(abs(e) for e in errors.values()):.2f} | "
                             f"{100 * errors[worst]:+.2f} ({worst}) |")
    removal = [r for r in results if "before" in r["tools"]["volmesh"]]
    if removal:
        lines += ["", "Sliver removal: the refined mesh before and after volmesh's pumping and perturbation / CGAL's exude_mesh_3 "
                  "(sliver_bound 0, time_limit 0); radius-radius ratio histograms normalized to [0, 1] (3 r/R), percent of tets in tenths:", "",
                  "| case | tool | stage | min / max dihedral | tets < 10° | radius-radius histogram (0-0.1 … 0.9-1) |",
                  "|---|---|---|---|---|---|"]
        for r in removal:
            for tool in ("volmesh", "cgal"):
                t = r["tools"][tool]
                name = "volmesh" if tool == "volmesh" else "CGAL seq"
                stages = (("refined", t["before"]), ("pumped", t["pumped"]), ("pumped + perturbed", t)) if tool == "volmesh" else \
                    (("refined", t["before"]), ("exuded", t))
                for stage, figures in stages:
                    lines.append(f"| {r['case']} | {name} | {stage} | {figures['min_dihedral']:.2f} / {figures['max_dihedral']:.2f} | "
                                 f"{figures['below_10']:,} | " + " ".join(f"{p:.2f}" for p in tenths(figures["radius_ratio"])) + " |")
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build", default=str(ROOT / "build-bench"), help="build folder configured with -DVOLMESH_BENCH=ON")
    parser.add_argument("--out", default=str(ROOT / "bench-results"), help="folder for the meshes, report.md and report.json")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--scaling-repeat", type=int, default=None, help="rounds of the scaling cases (default: --repeat)")
    parser.add_argument("--cases", default="all", help="comma-separated case names, 'scaling', or 'all'")
    parser.add_argument("--no-parallel", action="store_true", help="skip CGAL's Parallel_tag runs")
    parser.add_argument("--data", help="folder with the anatomy images (brodmann.nii.gz, JHU-WhiteMatter-labels-1mm.nii.gz, "
                        "inia19-t1-brain.nii.gz): adds them, and the liver at the defaults and --preset fine, as cases")
    args = parser.parse_args()
    bin_dir, work = Path(args.build) / "bin", Path(args.out)
    work.mkdir(parents=True, exist_ok=True)
    # The commit when the run starts (the binaries should be built from it; a commit made during a long run
    # would otherwise be named).
    commit = subprocess.run(["git", "-C", str(ROOT), "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    images = work / "images"
    run_measured([bin_dir / "bench_images", images])
    main_cases, scaling_cases = cases(images)
    if args.data:
        main_cases += anatomy_cases(args.data, work, bin_dir)
    wanted = None if args.cases == "all" else set(args.cases.split(","))
    results = [measure(bin_dir, c, args.repeat, work, not args.no_parallel) for c in main_cases if wanted is None or c["name"] in wanted]
    scaling_repeat = args.scaling_repeat or args.repeat
    scaling = [measure(bin_dir, c, scaling_repeat, work, False) for c in scaling_cases] if wanted is None or "scaling" in wanted else []
    (work / "report.json").write_text(json.dumps({"commit": commit, "repeat": args.repeat, "cases": results, "scaling": scaling}, indent=1))
    report = markdown(results, scaling, args.repeat, commit)
    (work / "report.md").write_text(report)
    print(report)


if __name__ == "__main__":
    main()
