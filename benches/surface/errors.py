"""Volume and area of meshes against the sphere of N dx^3 (meshio).

usage: /usr/bin/python3 errors.py N DX MESH...
"""
import sys

import meshio
import numpy as np

n, dx = int(sys.argv[1]), float(sys.argv[2])
v0 = n * dx**3
a0 = 4 * np.pi * (3 * v0 / (4 * np.pi)) ** (2 / 3)
for path in sys.argv[3:]:
    m = meshio.read(path)
    p = m.points.astype(float)
    t = np.concatenate([c.data for c in m.cells if c.type == "triangle"])
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    vol = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6
    area = 0.5 * np.linalg.norm(np.cross(b - a, c - a), axis=1).sum()
    print(f"{path}: {len(t)} triangles, volume {100 * (vol / v0 - 1):+.2f}%, area {100 * (area / a0 - 1):+.2f}%")
