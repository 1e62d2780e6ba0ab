#!/usr/bin/env python3
"""Mesh a NIfTI segmentation (a label map) with volmesh and write a Gmsh .msh for the solver.

    PYTHONPATH=build/python python3 pipelines/python/examples/mesh_nifti.py seg.nii.gz seg.msh [--tissues t.txt]

nibabel reads the file and volmesh.from_nibabel turns its RAS affine into volmesh's LPS geometry (the voxels
stay in their stored integer type); volmesh.mesh_file(path) would read it with volmesh's own reader instead.
"""
import argparse
import time

import nibabel as nib

import volmesh


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("segmentation", help="NIfTI label map (.nii, .nii.gz)")
    parser.add_argument("output", help="mesh file: .msh, .vtu, .inp, .mesh, .feb ...")
    parser.add_argument("--tissues", help="LABEL NAME table naming (and selecting) the labels")
    parser.add_argument("--preset", default="default", choices=["coarse", "default", "fine"])
    args = parser.parse_args()

    array, geometry = volmesh.from_nibabel(nib.load(args.segmentation))
    print(f"{args.segmentation}: {array.shape} voxels of {array.dtype}, spacing {tuple(round(s, 3) for s in geometry['spacing'])} mm")
    stages = []

    def progress(stage, fraction):  # one line per stage
        if not stages or stages[-1] != stage:
            stages.append(stage)
            print(f"  {stage}", flush=True)

    start = time.monotonic()
    mesh = volmesh.mesh(array, **geometry, tissues=args.tissues, preset=args.preset, name=args.segmentation, progress=progress)
    print(f"{mesh!r} in {time.monotonic() - start:.1f} s")
    check = mesh.check()
    print(f"valid: {'yes' if check['ok'] else 'no: ' + check['findings'][0]}; "
          f"min dihedral angle {mesh.quality()['min_dihedral_deg']:.1f} deg")
    for label, figures in check["labels"].items():
        name = mesh.tissues.get(int(label), "")
        print(f"  label {label:>4} {name:<12} {figures['tets']:>8} tets {figures['volume_mm3']:>12.1f} mm3  Euler {figures['euler_characteristic']}")
    mesh.write(args.output)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
