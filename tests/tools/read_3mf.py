#!/usr/bin/env python3
"""Reads a 3MF package the way a slicer does (zipfile + XML) and prints one line per triangle:
"<p1> <mmu_segmentation state> <paint_color state> <lowest z> <highest z>" (state -1 where the
attribute is absent; z of the triangle's vertices above the model's lowest point, as a slicer
places it on the bed),
after a header line "unit=<unit> vertices=<n> triangles=<n> extent=<longest side> colors=<#rrggbb,...>".

The states are decoded as PrusaSlicer's TriangleSelector::deserialize reads them: the hex string
is read last character first, each digit gives 4 bits (least significant first); a leaf's first
nibble has 0 in its two low bits (no split), then xx = state for state < 3, or xx = 0b11 and the
next nibble + 3."""
import sys
import xml.etree.ElementTree as ET
import zipfile

CORE = "{http://schemas.microsoft.com/3dmanufacturing/core/2015/02}"
MAT = "{http://schemas.microsoft.com/3dmanufacturing/material/2015/02}"
SLIC3R = "{http://schemas.slic3r.org/3mf/2017/06}"


def decode(code):
    if code is None:
        return -1
    nibbles = [int(c, 16) for c in reversed(code)]
    first = nibbles[0]
    if first & 0b11:
        raise ValueError("split triangle: " + code)
    if (first & 0b1100) != 0b1100:
        state, used = first >> 2, 1
    else:
        state, used = nibbles[1] + 3, 2
    if used != len(nibbles):
        raise ValueError("trailing nibbles in " + code)
    return state


def main(path):
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        for required in ("[Content_Types].xml", "_rels/.rels", "3D/3dmodel.model"):
            if required not in names:
                raise SystemExit("missing " + required)
        if z.testzip() is not None:
            raise SystemExit("bad CRC")
        rels = ET.fromstring(z.read("_rels/.rels"))
        targets = [r.get("Target") for r in rels]
        if "/3D/3dmodel.model" not in targets:
            raise SystemExit("no relationship to /3D/3dmodel.model")
        model = ET.fromstring(z.read("3D/3dmodel.model"))
    colors = [c.get("color") for c in model.iter(MAT + "color")]
    verts = [(float(v.get("x")), float(v.get("y")), float(v.get("z"))) for v in model.iter(CORE + "vertex")]
    tris = list(model.iter(CORE + "triangle"))
    extent = max(max(v[k] for v in verts) - min(v[k] for v in verts) for k in range(3))
    print("unit=%s vertices=%d triangles=%d extent=%.9g colors=%s" %
          (model.get("unit"), len(verts), len(tris), extent, ",".join(colors)))
    lo = min(v[2] for v in verts)
    for t in tris:
        zs = [verts[int(t.get(k))][2] - lo for k in ("v1", "v2", "v3")]
        print(t.get("p1"), decode(t.get(SLIC3R + "mmu_segmentation")), decode(t.get("paint_color")),
              "%.9g %.9g" % (min(zs), max(zs)))


if __name__ == "__main__":
    main(sys.argv[1])
