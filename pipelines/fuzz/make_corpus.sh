#!/usr/bin/env bash
# make_corpus.sh VOLMESH WRITE_TEST_DICOM FOLDER: writes the seed inputs of every fuzz target, one small
# valid file of each kind (FOLDER/<target>/seed-*), made by volmesh's own writers. The committed corpus
# (pipelines/fuzz/corpus) started from these; run.sh adds what the fuzzer finds.
set -euo pipefail
volmesh=$1
write_dicom=$2
out=$3
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$out"/{nrrd,seg,nifti,metaimage,inr,dicom,vdb,msh,vtu,medit,manifest,tissues}

# An 8^3 label map (two nested balls, rotated frame) and the same as a grey level.
python3 - "$work" <<'PY'
import math, struct, sys
n = 8
labels, grey = bytearray(), bytearray()
for k in range(n):
    for j in range(n):
        for i in range(n):
            d = math.dist((i, j, k), (3.5, 3.5, 3.5))
            labels.append(2 if d < 1.5 else 1 if d < 3.2 else 0)
            grey += struct.pack("<f", 3.2 - d)
head = ("NRRD0004\ntype: %s\ndimension: 3\nspace: left-posterior-superior\nsizes: 8 8 8\n"
        "space directions: (0.8,0.6,0) (-0.6,0.8,0) (0,0,1.5)\nspace origin: (10,-20,30)\nendian: little\nencoding: raw\n\n")
open(sys.argv[1] + "/labels.nrrd", "wb").write((head % "uint8").encode() + bytes(labels))
open(sys.argv[1] + "/grey.nrrd", "wb").write((head % "float").encode() + bytes(grey))
PY
for kind in labels grey; do
  cp "$work/$kind.nrrd" "$out/nrrd/seed-$kind.nrrd"
  "$volmesh" convert "$work/$kind.nrrd" "$out/nifti/seed-$kind.nii"
  "$volmesh" convert "$work/$kind.nrrd" "$out/metaimage/seed-$kind.mha"
  "$volmesh" convert "$work/$kind.nrrd" "$out/inr/seed-$kind.inr"
  "$volmesh" convert "$work/$kind.nrrd" "$out/vdb/seed-$kind.vdb"
done
# 3D Slicer segmentations: the label map as volmesh writes one (3-D, gzip), and a layered raw one whose two
# segments overlap, with the fields Slicer writes.
"$volmesh" convert "$work/labels.nrrd" "$out/seg/seed-3d.seg.nrrd"
python3 - "$out/seg/seed-layers.seg.nrrd" <<'PY'
import sys
n, layers = 6, 2
data = bytearray(layers * n ** 3)
for k in range(n):
    for j in range(n):
        for i in range(n):
            at = layers * (i + n * (j + n * k))
            data[at] = 1 if i < 4 else 2
            data[at + 1] = 1 if 2 <= i and j < 3 else 0
head = ["NRRD0004", "type: unsigned char", "dimension: 4", "space: left-posterior-superior", "sizes: 2 6 6 6",
        "space directions: none (0.8,0.6,0) (-0.6,0.8,0) (0,0,1.5)", "kinds: list domain domain domain", "encoding: raw",
        "space origin: (10,-20,30)"]
for number, (name, layer, value, extent) in enumerate([("bone", 0, 1, "0 3 0 5 0 5"), ("fat", 0, 2, "4 5 0 5 0 5"), ("tumour", 1, 1, "2 5 0 2 0 5")]):
    head += ["Segment%d_%s:=%s" % (number, key, v) for key, v in
             [("Color", "0.5 0.6 0.7"), ("Extent", extent), ("ID", "Segment_%d" % number), ("LabelValue", value), ("Layer", layer), ("Name", name)]]
head += ["Segmentation_MasterRepresentation:=Binary labelmap", "Segmentation_ReferenceImageExtentOffset:=0 0 0"]
open(sys.argv[1], "wb").write(("\n".join(head) + "\n\n").encode() + bytes(data))
PY
"$write_dicom" "$work/dicom" regular
cp "$work/dicom/slice00007.dcm" "$out/dicom/seed-ct.dcm"

"$volmesh" mesh "$work/labels.nrrd" --max-vertices 60 -o "$work/m.msh" -o "$work/m.vtu" -o "$work/m.mesh" >/dev/null 2>&1
cp "$work/m.msh" "$out/msh/seed.msh"
cp "$work/m.vtu" "$out/vtu/seed.vtu"
cp "$work/m.faces.vtu" "$out/vtu/seed.faces.vtu"
cp "$work/m.mesh" "$out/medit/seed.mesh"
# The same mesh with 10-node tets: the readers' order-2 paths (TetrahedraP2, Gmsh type 11, VTK type 24).
"$volmesh" mesh "$work/labels.nrrd" --max-vertices 60 --order 2 -o "$work/q.msh" -o "$work/q.vtu" -o "$work/q.mesh" >/dev/null 2>&1
cp "$work/q.msh" "$out/msh/seed-order2.msh"
cp "$work/q.vtu" "$out/vtu/seed-order2.vtu"
cp "$work/q.mesh" "$out/medit/seed-order2.mesh"

printf 'case_id,input,options,preset\ncase1,a.nrrd,--iso 2.9 --smooth 0.5,fine\n"case 2",b/c.nii.gz,"--labels 1,2",\n' >"$out/manifest/seed.csv"
printf '0 Background 0 0 0 0\n1 bone 241 214 145 255\n2,"grey matter"\n# a comment\n3 white_matter\n' >"$out/tissues/seed-slicer.txt"
