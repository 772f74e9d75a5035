"""Read froth's mesh files with meshio (an independent reader) and check them.

usage: python3 meshio_check.py FLUID[,FLUID...] FILE...

For every OBJ and PLY: meshio reads it, it holds triangles only, the PLY
carries normals, velocity and c_<fluid> for every fluid; for every mesh
that is not an interface, each undirected edge is used by exactly two
triangles (closed) and each directed edge once (consistently oriented).
Prints one line per file; exits 1 on the first failure.
"""
import sys
from collections import Counter

import meshio
import numpy as np


def main():
    fluids = sys.argv[1].split(",")
    for path in sys.argv[2:]:
        m = meshio.read(path)
        tris = [c.data for c in m.cells if c.type == "triangle"]
        others = [c.type for c in m.cells if c.type != "triangle"]
        if others:
            fail(path, f"non-triangle cells {others}")
        tri = np.concatenate(tris) if tris else np.zeros((0, 3), dtype=int)
        if path.endswith(".ply"):
            want = ["nx", "ny", "nz", "vx", "vy", "vz"] + [f"c_{f}" for f in fluids]
            missing = [k for k in want if k not in m.point_data]
            if missing:
                fail(path, f"missing vertex attributes {missing}")
            if not all(np.isfinite(m.point_data[k]).all() for k in want):
                fail(path, "non-finite attribute")
        else:
            if len(tri) and "obj:vn" not in m.point_data:
                fail(path, "no normals")
        if "interface." not in path.rsplit("/", 1)[-1] and len(tri):
            directed = Counter()
            for a, b, c in tri:
                for e in ((a, b), (b, c), (c, a)):
                    directed[(int(e[0]), int(e[1]))] += 1
            undirected = Counter()
            for (a, b), n in directed.items():
                undirected[(min(a, b), max(a, b))] += n
            open_edges = sum(1 for n in undirected.values() if n != 2)
            twice = sum(1 for n in directed.values() if n != 1)
            if open_edges or twice:
                fail(path, f"{open_edges} edges not used twice, {twice} directed edges repeated")
        print(f"{path}: {len(m.points)} points, {len(tri)} triangles, ok")


def fail(path, why):
    print(f"{path}: {why}")
    sys.exit(1)


main()
