#!/usr/bin/env python3
"""Writes the particle centres of a foamdem .vtu (binary, UInt64 headers) as an OpenFOAM
vectorField file, the positionsFile of DPMFoam's manualInjection.

    vtu_to_positions.py PARTICLES.vtu OUT [--shift DX DY DZ]

--shift adds a vector to every centre (foamdem and the tutorial may place the box differently).
"""
import base64
import re
import struct
import sys


def points(path):
    text = open(path, encoding="ascii").read()
    m = re.search(r"<Points>\s*<DataArray[^>]*>([^<]*)</DataArray>", text)
    if not m:
        sys.exit(f"{path}: no <Points> data array: expected a foamdem particles .vtu")
    head = re.search(r"<Points>\s*(<DataArray[^>]*>)", text).group(1)
    if 'format="binary"' not in head or 'type="Float64"' not in head:
        sys.exit(f"{path}: Points array {head}: expected binary Float64")
    raw = base64.b64decode(m.group(1).strip())
    (nbytes,) = struct.unpack_from("<Q", raw, 0)
    vals = struct.unpack_from(f"<{nbytes // 8}d", raw, 8)
    if len(vals) % 3:
        sys.exit(f"{path}: {len(vals)} coordinates: expected a multiple of 3")
    return [vals[i:i + 3] for i in range(0, len(vals), 3)]


def main():
    args = sys.argv[1:]
    shift = (0.0, 0.0, 0.0)
    if "--shift" in args:
        k = args.index("--shift")
        shift = tuple(float(v) for v in args[k + 1:k + 4])
        del args[k:k + 4]
    if len(args) != 2:
        sys.exit(__doc__)
    pts = points(args[0])
    with open(args[1], "w", encoding="ascii") as f:
        f.write("FoamFile\n{\n    version 2.0;\n    format ascii;\n    class vectorField;\n"
                "    location \"constant\";\n    object kinematicCloudPositions;\n}\n\n")
        f.write(f"{len(pts)}\n(\n")
        for p in pts:
            f.write("({:.9g} {:.9g} {:.9g})\n".format(*(a + b for a, b in zip(p, shift))))
        f.write(")\n")
    print(f"{args[1]}: {len(pts)} positions from {args[0]}")


main()
