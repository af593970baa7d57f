#!/usr/bin/python3
"""Midpoint subdivision of a triangle mesh: each triangle becomes four.

Reads an ASCII or binary little-endian PLY with float x y z vertices and triangle faces
(a `list uchar int` property), writes a binary little-endian PLY. Used by
tools/fetch_assets.sh to turn the 871k-triangle Stanford dragon into a 3.5M-triangle
mesh for the mesh-heavy benchmarks.

Usage: tools/subdivide_mesh.py IN.ply OUT.ply [LEVELS]
"""
import os
import sys

import numpy as np


def read_ply(path):
    with open(path, "rb") as f:
        header = []
        while True:
            line = f.readline().decode("ascii").strip()
            header.append(line)
            if line == "end_header":
                break
        fmt = next(h.split()[1] for h in header if h.startswith("format"))
        nv = next(int(h.split()[2]) for h in header if h.startswith("element vertex"))
        nf = next(int(h.split()[2]) for h in header if h.startswith("element face"))
        vprops = []
        in_vertex = False
        for h in header:
            if h.startswith("element"):
                in_vertex = h.startswith("element vertex")
            elif h.startswith("property") and in_vertex:
                vprops.append(h.split()[-1])
        if fmt == "ascii":
            data = f.read().split()
            vals = np.array(data[: nv * len(vprops)], dtype=np.float64).reshape(nv, len(vprops))
            verts = vals[:, [vprops.index("x"), vprops.index("y"), vprops.index("z")]]
            faces = np.array(data[nv * len(vprops):], dtype=np.int64).reshape(nf, 4)
            if not np.all(faces[:, 0] == 3):
                sys.exit(f"{path}: only triangle faces are supported")
            faces = faces[:, 1:]
        elif fmt == "binary_little_endian":
            vdt = np.dtype([(p, "<f4") for p in vprops])
            v = np.frombuffer(f.read(vdt.itemsize * nv), dtype=vdt)
            verts = np.stack([v["x"], v["y"], v["z"]], axis=1).astype(np.float64)
            fdt = np.dtype([("n", "u1"), ("i", "<i4", (3,))])
            fr = np.frombuffer(f.read(fdt.itemsize * nf), dtype=fdt)
            faces = fr["i"].astype(np.int64)
        else:
            sys.exit(f"{path}: unsupported PLY format {fmt}")
    return verts, faces


def subdivide(verts, faces):
    edges = np.concatenate([faces[:, [0, 1]], faces[:, [1, 2]], faces[:, [2, 0]]])
    edges.sort(axis=1)
    unique, inverse = np.unique(edges, axis=0, return_inverse=True)
    mids = 0.5 * (verts[unique[:, 0]] + verts[unique[:, 1]])
    base = len(verts)
    n = len(faces)
    m01, m12, m20 = (inverse[:n] + base, inverse[n:2 * n] + base, inverse[2 * n:] + base)
    a, b, c = faces[:, 0], faces[:, 1], faces[:, 2]
    new_faces = np.concatenate([
        np.stack([a, m01, m20], 1), np.stack([m01, b, m12], 1),
        np.stack([m20, m12, c], 1), np.stack([m01, m12, m20], 1)])
    return np.concatenate([verts, mids]), new_faces


def write_ply(path, verts, faces):
    tmp = path + ".part"
    with open(tmp, "wb") as f:
        f.write((f"ply\nformat binary_little_endian 1.0\ncomment midpoint subdivision\n"
                 f"element vertex {len(verts)}\nproperty float x\nproperty float y\nproperty float z\n"
                 f"element face {len(faces)}\nproperty list uchar int vertex_indices\nend_header\n").encode())
        f.write(verts.astype("<f4").tobytes())
        fdt = np.dtype([("n", "u1"), ("i", "<i4", (3,))])
        rec = np.empty(len(faces), dtype=fdt)
        rec["n"] = 3
        rec["i"] = faces
        f.write(rec.tobytes())
    os.replace(tmp, path)


def main():
    if len(sys.argv) not in (3, 4):
        sys.exit(__doc__)
    levels = int(sys.argv[3]) if len(sys.argv) == 4 else 1
    verts, faces = read_ply(sys.argv[1])
    for _ in range(levels):
        verts, faces = subdivide(verts, faces)
    write_ply(sys.argv[2], verts, faces)
    print(f"{sys.argv[2]}: {len(faces)} triangles")


if __name__ == "__main__":
    main()
