"""Reads the MSH 4.1 meshes that write_test_meshes wrote into dolfinx (0.5) and solves a problem on one.

Usage: python3 check_dolfinx.py FOLDER

- ball.msh: cell tags all 1 (the label), facet tags (physical surface 1, "ball_outside") on exactly the
  exterior facets; then -laplace(u) = 6 in the unit ball, whose solution with u = 0 on the sphere is
  u = 1 - r^2, with P2 Lagrange elements, twice:
  - u = 0 on the tagged boundary: the relative L2 error is the discretization error of this mesh, all of it
    from the polyhedral approximation of the sphere (P2 holds 1 - r^2 exactly; the mesh's volume is 1.7%
    short of the ball's). Measured 0.0262 for the 8-cubes-per-axis ball; the bound is 0.04.
  - u = 1 - r^2 interpolated on the tagged boundary: then P2 is exact on the polyhedron, so any error above
    rounding would be a mesh read wrongly (node order, connectivity, facets). Measured 3e-15; bound 1e-10.
- box.msh: cell tags {3, 7} with the counts of expected.json, facet tags 1..3 with the triangle counts of
  its face label pairs.
Exits non-zero with a message at the first failure.
"""
import json
import os
import sys

try:
    import numpy as np
    import ufl
    from mpi4py import MPI
    from petsc4py import PETSc
    import dolfinx
    import dolfinx.fem.petsc
    import dolfinx.io.gmshio as gmshio
    import gmsh
    # The form compiler logs every JIT compilation at INFO level on the root logger.
    import logging
    logging.getLogger().setLevel(logging.WARNING)
except ImportError:
    # ctest runs this with Debian's python3 (tests/CMakeLists.txt), which sees the Debian packages.
    sys.exit("check_dolfinx: dolfinx, petsc4py or gmsh is missing: apt-get install python3-dolfinx python3-gmsh")

RELATIVE_L2_BOUND_ZERO_BC = 0.04
RELATIVE_L2_BOUND_EXACT_BC = 1e-10
checks = 0


def fail(message):
    sys.exit("check_dolfinx: FAILED: " + message)


def passed(what):
    global checks
    checks += 1
    print("ok  " + what)


def read_msh(path):
    """(mesh, cell tags, facet tags) through dolfinx.io.gmshio.read_from_msh.

    Debian's dolfinx 0.5.2 ships a read_from_msh whose body returns an undefined name (NameError) after
    loading the file; the documented steps it means to run (gmsh.merge, then model_to_mesh) are done here
    when that happens, so this check tests the file and not that packaging bug.
    """
    try:
        return gmshio.read_from_msh(path, MPI.COMM_WORLD, 0, gdim=3)
    except NameError:
        gmsh.initialize()
        try:
            gmsh.option.setNumber("General.Terminal", 0)
            gmsh.model.add("volmesh check")
            gmsh.merge(path)
            return gmshio.model_to_mesh(gmsh.model, MPI.COMM_WORLD, 0, gdim=3)
        finally:
            gmsh.finalize()


def counts(tags):
    values, n = np.unique(tags.values, return_counts=True)
    return {int(v): int(c) for v, c in zip(values, n)}


def check_ball(path, expected):
    mesh, cell_tags, facet_tags = read_msh(path)
    tdim = mesh.topology.dim
    if mesh.topology.index_map(tdim).size_global != expected["tets"]:
        fail("ball.msh: %d cells, expected %d" % (mesh.topology.index_map(tdim).size_global, expected["tets"]))
    if counts(cell_tags) != {1: expected["tets"]}:
        fail("ball.msh: cell tags %s, expected all %d cells tagged 1" % (counts(cell_tags), expected["tets"]))
    passed("ball.msh: %d cells, all tagged 1" % expected["tets"])

    mesh.topology.create_connectivity(tdim - 1, tdim)
    exterior = np.sort(dolfinx.mesh.exterior_facet_indices(mesh.topology))
    boundary = np.sort(facet_tags.indices[facet_tags.values == 1])
    if counts(facet_tags) != {1: expected["faces"]} or not np.array_equal(boundary, exterior):
        fail("ball.msh: facet tags %s on %d facets, expected tag 1 on the %d exterior facets"
             % (counts(facet_tags), len(boundary), len(exterior)))
    passed("ball.msh: facet tag 1 on exactly the %d exterior facets" % len(exterior))

    V = dolfinx.fem.FunctionSpace(mesh, ("Lagrange", 2))
    u, v = ufl.TrialFunction(V), ufl.TestFunction(V)
    a = ufl.inner(ufl.grad(u), ufl.grad(v)) * ufl.dx
    L = dolfinx.fem.Constant(mesh, PETSc.ScalarType(6.0)) * v * ufl.dx
    dofs = dolfinx.fem.locate_dofs_topological(V, tdim - 1, boundary)
    x = ufl.SpatialCoordinate(mesh)
    exact = 1 - ufl.dot(x, x)
    scale = np.sqrt(dolfinx.fem.assemble_scalar(dolfinx.fem.form(exact ** 2 * ufl.dx)))
    cases = (("u = 0 on the sphere", lambda p: 0 * p[0], RELATIVE_L2_BOUND_ZERO_BC),
             ("u = 1 - r^2 on the boundary", lambda p: 1 - (p[0] ** 2 + p[1] ** 2 + p[2] ** 2),
              RELATIVE_L2_BOUND_EXACT_BC))
    for what, boundary_value, bound in cases:
        g = dolfinx.fem.Function(V)
        g.interpolate(boundary_value)
        problem = dolfinx.fem.petsc.LinearProblem(a, L, bcs=[dolfinx.fem.dirichletbc(g, dofs)],
                                                  petsc_options={"ksp_type": "preonly", "pc_type": "lu"})
        uh = problem.solve()
        relative = np.sqrt(dolfinx.fem.assemble_scalar(dolfinx.fem.form((uh - exact) ** 2 * ufl.dx))) / scale
        if not relative < bound:
            fail("ball.msh: -laplace(u) = 6, %s, P2: relative L2 error %.3g against 1 - r^2, expected < %g"
                 % (what, relative, bound))
        passed("ball.msh: -laplace(u) = 6, %s, P2: relative L2 error against 1 - r^2 %.3g (< %g)"
               % (what, relative, bound))


def check_box(path, expected):
    mesh, cell_tags, facet_tags = read_msh(path)
    want_cells = {int(l): n for l, n in expected["tets_per_label"].items()}
    if counts(cell_tags) != want_cells:
        fail("box.msh: cell tags %s, expected %s" % (counts(cell_tags), want_cells))
    passed("box.msh: cell tags %s" % want_cells)
    want_facets = {i + 1: n for i, n in enumerate(expected["face_pairs"].values())}
    if counts(facet_tags) != want_facets:
        fail("box.msh: facet tags %s, expected %s (one per face label pair)" % (counts(facet_tags), want_facets))
    passed("box.msh: facet tags %s" % want_facets)


def main():
    if len(sys.argv) != 2:
        sys.exit("usage: check_dolfinx.py FOLDER (written by write_test_meshes)")
    folder = sys.argv[1]
    with open(os.path.join(folder, "expected.json")) as f:
        expected = json.load(f)
    check_ball(os.path.join(folder, "ball.msh"), expected["ball"])
    check_box(os.path.join(folder, "box.msh"), expected["box"])
    print("check_dolfinx: %d checks passed" % checks)


if __name__ == "__main__":
    main()
