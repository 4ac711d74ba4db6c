"""Post-processing shared by the cases' scripts: figure lines, VTK particle files, side views.

Standard library only (the cases run on a fresh Debian 12 machine); plots through gnuplot,
which scripts/install brings.

A case's post script imports it with
    sys.path.insert(0, os.path.join(ROOT, "scripts", "post")); import foamdem_post as fp
"""

import base64
import os
import struct
import subprocess
import sys
import xml.etree.ElementTree as ET

_FIGURES = []


def figure(case, name, value, unit, reference, source, tolerance, kind="rel", fmt="{:.6g}"):
    """Prints one figure line and returns whether it passes.

    kind "rel": |value/reference - 1| <= tolerance (tolerance a fraction, printed in %);
    "abs": |value - reference| <= tolerance (in the value's unit);
    "max": value <= reference (tolerance unused, printed as "at most");
    "min": value >= reference.
    The line's form is the project's: `figure: <case>/<name> = <value> <unit>; reference
    <value> (<source>); tolerance <tol>; pass|MISS`.
    """
    if value is None or value != value:  # missing or NaN never passes
        ok = False
    elif kind == "rel":
        ok = reference != 0 and abs(value / reference - 1.0) <= tolerance
    elif kind == "abs":
        ok = abs(value - reference) <= tolerance
    elif kind == "max":
        ok = value <= reference
    elif kind == "min":
        ok = value >= reference
    else:
        raise ValueError("figure kind " + kind)
    tol = {
        "rel": "{:g}%".format(100 * tolerance) if kind == "rel" else None,
        "abs": ("+-" + fmt + " {}").format(tolerance, unit).strip() if kind == "abs" else None,
        "max": "at most the reference",
        "min": "at least the reference",
    }[kind]
    val = "nan" if value is None else fmt.format(value)
    u = " " + unit if unit else ""
    line = "figure: {}/{} = {}{}; reference {}{} ({}); tolerance {}; {}".format(
        case, name, val, u, fmt.format(reference), u, source, tol, "pass" if ok else "MISS")
    print(line, flush=True)
    _FIGURES.append((case, name, value, ok))
    return ok


def all_passed():
    """Whether every figure printed so far passed."""
    return all(ok for (_, _, _, ok) in _FIGURES)


def read_vtu(path):
    """Points and point data of a foamdem particle file (VTK XML, inline base64 binary).

    Returns {"points": [(x, y, z)...], "<name>": [values or tuples]...}.
    """
    fmt_of = {"Float64": "d", "Float32": "f", "UInt64": "Q", "Int64": "q", "UInt32": "I",
              "Int32": "i", "UInt8": "B", "Int8": "b", "UInt16": "H", "Int16": "h"}
    root = ET.parse(path).getroot()
    header = "Q" if root.get("header_type", "UInt32") == "UInt64" else "I"
    hsize = struct.calcsize(header)
    out = {}
    piece = root.find("./UnstructuredGrid/Piece")
    if piece is None:
        raise ValueError(path + ": no UnstructuredGrid piece")
    for parent, key in ((piece.find("Points"), "points"), (piece.find("PointData"), None)):
        if parent is None:
            continue
        for arr in parent.findall("DataArray"):
            name = key or arr.get("Name")
            comps = int(arr.get("NumberOfComponents", "1"))
            code = fmt_of[arr.get("type")]
            text = (arr.text or "").strip()
            if arr.get("format") == "binary":
                raw = base64.b64decode(text)
                nbytes = struct.unpack("<" + header, raw[:hsize])[0]
                data = raw[hsize:hsize + nbytes]
                vals = struct.unpack("<%d%s" % (nbytes // struct.calcsize(code), code), data)
            else:
                vals = [float(v) for v in text.split()]
            if comps > 1:
                vals = [tuple(vals[i:i + comps]) for i in range(0, len(vals), comps)]
            out[name] = list(vals)
    return out


def last_vtu(folder, prefix="particles_"):
    """The newest particle file of a VTK folder (by its index), or None."""
    if not os.path.isdir(folder):
        return None
    files = sorted(f for f in os.listdir(folder) if f.startswith(prefix) and f.endswith(".vtu"))
    return os.path.join(folder, files[-1]) if files else None


def gnuplot(script):
    """Runs gnuplot on a script; a failure is reported, not hidden."""
    r = subprocess.run(["gnuplot"], input=script, text=True, capture_output=True)
    if r.returncode != 0:
        sys.stderr.write("gnuplot failed:\n" + r.stderr + r.stdout + "\nits script:\n" + script)
        raise SystemExit(1)


def side_view(vtu, png, title, axes=(0, 2), bounds=None, vmax=None, label=None):
    """A picture of the particles seen from the side: each sphere a disc of its radius at its
    centre projected on `axes` (default x and z), coloured by its speed. Spheres nearer the
    viewer are drawn last (the view looks along the remaining axis, from its low side).

    bounds: ((h_min, h_max), (v_min, v_max)) of the picture, default the particles' extent.
    """
    d = read_vtu(vtu)
    pts, vel, rad = d["points"], d.get("velocity"), d.get("radius")
    if not pts:
        raise SystemExit(vtu + ": no particles to draw")
    depth = 3 - axes[0] - axes[1]
    order = sorted(range(len(pts)), key=lambda i: -pts[i][depth])
    speed = [(sum(c * c for c in vel[i]) ** 0.5 if vel else 0.0) for i in range(len(pts))]
    dat = png[:-4] + ".dat"
    with open(dat, "w") as f:
        for i in order:
            r = rad[i] if rad else 0.0
            f.write("%.6e %.6e %.6e %.6e\n" % (pts[i][axes[0]], pts[i][axes[1]], r, speed[i]))
    if bounds is None:
        h = [p[axes[0]] for p in pts]
        v = [p[axes[1]] for p in pts]
        rm = max(rad) if rad else 0.0
        bounds = ((min(h) - rm, max(h) + rm), (min(v) - rm, max(v) + rm))
    (h0, h1), (v0, v1) = bounds
    top = vmax if vmax is not None else max(max(speed), 1e-12)
    aspect = (v1 - v0) / max(h1 - h0, 1e-30)
    width = 700 if aspect >= 1 else 1100
    height = int(min(max(width * aspect, 300), 1100)) + 80
    names = "xyz"
    gnuplot("""
set terminal pngcairo size {w},{h} font ",11"
set output "{png}"
set title "{title}"
set size ratio -1
set xrange [{h0}:{h1}]
set yrange [{v0}:{v1}]
set xlabel "{hx} [m]"
set ylabel "{vx} [m]"
set cbrange [0:{top}]
set cblabel "{label}"
set palette rgbformulae 33,13,10
set style fill solid noborder
unset key
plot "{dat}" using 1:2:3:4 with circles lc palette
""".format(w=width, h=height, png=png, title=title, h0=h0, h1=h1, v0=v0, v1=v1,
           hx=names[axes[0]], vx=names[axes[1]], top=top, dat=dat,
           label=label or "speed [m/s]"))
    return png


def read_csv(path):
    """A CSV with a header line: {column: [floats]}."""
    with open(path) as f:
        head = f.readline().strip().split(",")
        cols = {h: [] for h in head}
        for line in f:
            vals = line.strip().split(",")
            if len(vals) != len(head):
                continue  # a line being written when the run stopped
            for h, v in zip(head, vals):
                cols[h].append(float(v))
    return cols


def stage_share(log_text, stage):
    """Percentage of the wall clock of a named stage in foamdem's stage table, or None."""
    for line in log_text.splitlines():
        parts = line.split()
        if len(parts) >= 3 and " ".join(parts[:-2]) == stage:
            try:
                return float(parts[-1])
            except ValueError:
                return None
    return None
