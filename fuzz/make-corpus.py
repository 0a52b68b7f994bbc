#!/usr/bin/env python3
"""Writes the small hand-made seed corpora in fuzz/corpus/<target>/ (valid and invalid files)."""
import json
import os
import struct

HERE = os.path.dirname(os.path.abspath(__file__))


def put(target, name, data):
    d = os.path.join(HERE, "corpus", target)
    os.makedirs(d, exist_ok=True)
    with open(os.path.join(d, name), "wb") as f:
        f.write(data if isinstance(data, bytes) else data.encode())


QUAD = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0.5, 0.5, 1)]

# ---------------------------------------------------------------- OBJ
put("fuzz_obj", "quad.obj", "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n")
put("fuzz_obj", "forms.obj", "mtllib a.mtl\r\no x\r\nv 0 0 0 1 0 0\r\nv 1 0 0 0 1 0\r\nv 0 1 0 0 0 1\r\n"
    "vt 0 0\r\nvn 0 0 1\r\ng g\r\ns 1\r\nusemtl m\r\nf 1/1 2/1 3/1\r\nf 1//1 2//1 3//1\r\nf -3/1/1 -2/1/1 -1/1/1\r\nl 1 2\r\n")
put("fuzz_obj", "bad-index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\nf 1 2 9\n")
put("fuzz_obj", "nan.obj", "v nan 0 0\nv 1 inf 0\nv 0 1 1e999\nf 1 2 3\n")

# ---------------------------------------------------------------- PLY
def ply_header(fmt, nv, nf, extra_vertex="", face_type="uchar int", strips=False):
    h = f"ply\nformat {fmt} 1.0\ncomment seed\nobj_info none\nelement vertex {nv}\n"
    h += "property float x\nproperty float y\nproperty float z\n" + extra_vertex
    if strips:
        h += f"element tristrips {nf}\nproperty list int int vertex_indices\n"
    else:
        h += f"element face {nf}\nproperty list {face_type} vertex_indices\n"
    return h + "end_header\n"

asc = ply_header("ascii", 5, 2, "property uchar red\nproperty uchar green\nproperty uchar blue\n")
asc += "".join(f"{x} {y} {z} 255 128 0\n" for x, y, z in QUAD) + "4 0 1 2 3\n3 0 1 4\n"
put("fuzz_ply", "ascii.ply", asc)

for fmt, e in (("binary_little_endian", "<"), ("binary_big_endian", ">")):
    b = ply_header(fmt, 5, 2, "property double nx\n", "uint8 uint32").encode()
    for x, y, z in QUAD:
        b += struct.pack(e + "fffd", x, y, z, 0.5)
    b += struct.pack(e + "B4I", 4, 0, 1, 2, 3) + struct.pack(e + "B3I", 3, 0, 1, 4)
    put("fuzz_ply", f"{fmt}.ply", b)

strip = [0, 1, 2, 3, -1, 4, 0, 0, 1]
b = ply_header("binary_little_endian", 5, 1, strips=True).encode()
for x, y, z in QUAD:
    b += struct.pack("<fff", x, y, z)
b += struct.pack("<i", len(strip)) + struct.pack(f"<{len(strip)}i", *strip)
put("fuzz_ply", "tristrips.ply", b)

skip = ("ply\nformat binary_little_endian 1.0\nelement junk 2\nproperty list uchar short w\nproperty char c\n"
        "element vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
        "element face 1\nproperty list uchar int vertex_index\nend_header\n").encode()
skip += struct.pack("<B2hb", 2, 1, 2, 7) + struct.pack("<Bb", 0, 8)
for x, y, z in QUAD[:3]:
    skip += struct.pack("<fff", x, y, z)
skip += struct.pack("<B3i", 3, 0, 1, 2)
put("fuzz_ply", "skip-element.ply", skip)
put("fuzz_ply", "huge-count.ply", ply_header("binary_little_endian", 4000000000, 1).encode() + b"\0" * 16)
put("fuzz_ply", "truncated.ply", b[: len(b) - 6])

# ---------------------------------------------------------------- OFF
off_v = "".join(f"{x} {y} {z}\n" for x, y, z in QUAD)
put("fuzz_off", "quad.off", "OFF\n# seed\n5 2 0\n" + off_v + "4 0 1 2 3\n3 0 1 4 255 0 0\n")
put("fuzz_off", "coff.off", "COFF\n5 1 0\n" + "".join(f"{x} {y} {z} 255 0 128 255\n" for x, y, z in QUAD) + "5 0 1 2 3 4\n")
put("fuzz_off", "cnoff.off", "CNOFF 3 1 0\n" + "".join(f"{x} {y} {z} 0 0 1 0.5 0.5 0.5\n" for x, y, z in QUAD[:3]) + "3 0 1 2\n")
put("fuzz_off", "bad.off", "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n")

# ---------------------------------------------------------------- STL
tris = [(QUAD[0], QUAD[1], QUAD[2]), (QUAD[0], QUAD[2], QUAD[3]), (QUAD[0], QUAD[1], QUAD[4])]
asc = "solid seed\n"
for t in tris:
    asc += "  facet normal 0 0 1\n    outer loop\n"
    asc += "".join(f"      vertex {x} {y} {z}\n" for x, y, z in t)
    asc += "    endloop\n  endfacet\n"
put("fuzz_stl", "ascii.stl", asc + "endsolid seed\n")
binary = b"solid but binary".ljust(80, b" ") + struct.pack("<I", len(tris))
for t in tris:
    binary += struct.pack("<3f", 0, 0, 1) + b"".join(struct.pack("<3f", *p) for p in t) + b"\0\0"
put("fuzz_stl", "binary.stl", binary)
put("fuzz_stl", "truncated.stl", binary[:-7])

# ---------------------------------------------------------------- scribbles
put("fuzz_scribbles", "strokes.json", json.dumps({
    "format": "polychrome-scribbles", "version": 1,
    "strokes": [
        {"color": "#ff0000", "points": [{"face": 0, "bary": [0.2, 0.3, 0.5]}, {"vertex": 3}]},
        {"color": "#00FF7f", "points": [{"position": [0.1, 0.2, 0.3]}]},
    ],
    "feature_lines": [{"points": [{"vertex": 1}, {"vertex": 2}]}],
}))
put("fuzz_scribbles", "empty.json", json.dumps({"format": "polychrome-scribbles", "version": 1, "strokes": []}))
put("fuzz_scribbles", "bad.json", '{"format": "polychrome-scribbles", "version": 2, "strokes": [{"color": "red"}]}')
