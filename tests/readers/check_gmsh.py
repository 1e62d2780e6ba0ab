"""Opens the .msh files that write_test_meshes wrote (4.1 ASCII, 4.1 binary, 2.2 ASCII) with Gmsh itself.

Usage: python3 check_gmsh.py FOLDER

For every file, through the gmsh Python API: the physical groups (dimension, tag, name) are the ones volmesh
promises (a 3-D group per label, tag = label; a 2-D group per face label pair, tags 1..P in increasing pair
order), the tets per volume group and the triangles per surface group match expected.json, every tet is
positively oriented, and each label's surface triangles, signed by the side the label is on, enclose exactly
its tets' volume (so normals point from `inside` to `outside`). For 4.1 files, Gmsh's oriented boundary of
each volume entity is the label's surfaces with the same signs. Then `gmsh -check FILE` must exit 0 without
an error. Exits non-zero with a message at the first failure.
"""
import json
import os
import subprocess
import sys

try:
    import gmsh
    import numpy as np
except ImportError:
    # ctest runs this with Debian's python3 (tests/CMakeLists.txt), which sees the Debian packages.
    sys.exit("check_gmsh: the gmsh Python module (and numpy) is missing: apt-get install python3-gmsh")

checks = 0


def fail(message):
    sys.exit("check_gmsh: FAILED: " + message)


def passed(what):
    global checks
    checks += 1
    print("ok  " + what)


def label_name(names, label):
    return "outside" if label == 0 else names.get(str(label), "label_%d" % label)


def tet_volumes(node_coords, tets):
    a, b, c, d = (node_coords[tets[:, k]] for k in range(4))
    return np.einsum("ij,ij->i", np.cross(b - a, c - a), d - a) / 6.0


def surface_flux(node_coords, triangles):
    """Sum of the signed volumes of the tets (origin, a, b, c): the volume enclosed by a closed, outward surface."""
    a, b, c = (node_coords[triangles[:, k]] for k in range(3))
    return float(np.sum(np.einsum("ij,ij->i", a, np.cross(b, c))) / 6.0)


def elements_of_group(dim, tag, element_type):
    """The node tags (one row per element) of the elements of `element_type` in physical group (dim, tag)."""
    rows = []
    for entity in gmsh.model.getEntitiesForPhysicalGroup(dim, tag):
        types, _, nodes = gmsh.model.mesh.getElements(dim, entity)
        for t, n in zip(types, nodes):
            if t != element_type:
                fail("entity (%d, %d) holds elements of type %d, expected only type %d"
                     % (dim, entity, t, element_type))
            rows.append(np.asarray(n, dtype=np.int64).reshape(-1, 4 if element_type == 4 else 3))
    return np.concatenate(rows) if rows else np.zeros((0, 4 if element_type == 4 else 3), dtype=np.int64)


def check_file(path, expected, is_msh41):
    name = os.path.basename(path)
    names = expected["label_names"]
    labels = sorted(int(l) for l in expected["tets_per_label"])
    pairs = [tuple(int(x) for x in key.split("_")) for key in expected["face_pairs"]]

    gmsh.initialize(["gmsh", "-v", "2"])
    try:
        gmsh.open(path)
        want_groups = sorted([(2, i + 1, label_name(names, p[0]) + "_" + label_name(names, p[1]))
                              for i, p in enumerate(pairs)] + [(3, l, label_name(names, l)) for l in labels])
        got_groups = sorted((d, t, gmsh.model.getPhysicalName(d, t)) for d, t in gmsh.model.getPhysicalGroups())
        if got_groups != want_groups:
            fail("%s: physical groups %s, expected %s" % (name, got_groups, want_groups))
        passed("%s: %d physical groups with the expected dimension, tag and name" % (name, len(got_groups)))

        tags, coords, _ = gmsh.model.mesh.getNodes()
        if len(tags) != expected["points"]:
            fail("%s: %d nodes, expected %d" % (name, len(tags), expected["points"]))
        node_coords = np.zeros((int(max(tags)) + 1, 3))
        node_coords[np.asarray(tags, dtype=np.int64)] = np.asarray(coords).reshape(-1, 3)

        volume_of = {}
        for l in labels:
            tets = elements_of_group(3, l, 4)
            if len(tets) != expected["tets_per_label"][str(l)]:
                fail("%s: physical volume %d has %d tets, expected %d"
                     % (name, l, len(tets), expected["tets_per_label"][str(l)]))
            v = tet_volumes(node_coords, tets)
            if np.any(v <= 0):
                fail("%s: %d tets of label %d are not positively oriented" % (name, int(np.sum(v <= 0)), l))
            volume_of[l] = float(np.sum(v))
        passed("%s: tets per physical volume %s, all positively oriented" % (name, expected["tets_per_label"]))

        triangles = {}
        for i, p in enumerate(pairs):
            triangles[p] = elements_of_group(2, i + 1, 2)
            want = expected["face_pairs"]["%d_%d" % p]
            if len(triangles[p]) != want:
                fail("%s: physical surface %d (%d_%d) has %d triangles, expected %d"
                     % (name, i + 1, p[0], p[1], len(triangles[p]), want))
        total = sum(len(t) for t in triangles.values())
        if total != expected["faces"]:
            fail("%s: %d triangles, expected %d" % (name, total, expected["faces"]))
        passed("%s: %d triangles, per physical surface as expected" % (name, total))

        for l in labels:
            flux = sum(surface_flux(node_coords, t) * (1 if p[0] == l else -1) for p, t in triangles.items() if l in p)
            if abs(flux - volume_of[l]) > 1e-9 * max(1.0, volume_of[l]):
                fail("%s: the surface of label %d encloses %.12g mm^3 (normals signed by side), its tets %.12g"
                     % (name, l, flux, volume_of[l]))
        passed("%s: every label's triangles enclose its tets' volume with normals pointing out of `inside`" % name)

        if is_msh41:
            for l in labels:
                want = sorted([i + 1 for i, p in enumerate(pairs) if p[0] == l] +
                              [-(i + 1) for i, p in enumerate(pairs) if p[1] == l])
                boundary = gmsh.model.getBoundary([(3, l)], combined=False, oriented=True, recursive=False)
                got = sorted(t for _, t in boundary)
                if got != want:
                    fail("%s: volume entity %d is bounded by surfaces %s, expected %s" % (name, l, got, want))
            passed("%s: volume entities bounded by their surfaces with outward signs" % name)
    finally:
        gmsh.finalize()

    run = subprocess.run(["gmsh", "-check", path], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                         universal_newlines=True, timeout=120)
    if run.returncode != 0 or "Error" in run.stdout or "Done checking mesh coherence" not in run.stdout:
        fail("%s: gmsh -check exited %d:\n%s" % (name, run.returncode, run.stdout))
    warnings = [line for line in run.stdout.splitlines() if "Warning" in line]
    passed("%s: gmsh -check exit 0, no error%s" % (name, "" if not warnings else ", warnings: " + "; ".join(warnings)))


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: check_gmsh.py FOLDER (written by write_test_meshes)")
    folder = sys.argv[1]
    with open(os.path.join(folder, "expected.json")) as f:
        expected = json.load(f)
    for mesh in ("box", "ball"):
        for suffix, is_msh41 in ((".msh", True), ("_binary.msh", True), ("_22.msh", False)):
            path = os.path.join(folder, mesh + suffix)
            if not os.path.exists(path):
                fail("%s is missing" % path)
            check_file(path, expected[mesh], is_msh41)
    print("check_gmsh: %d checks passed" % checks)


if __name__ == "__main__":
    main()
