#!/usr/bin/env python3
"""Figures of the liquid-fluidised bed (cases/liquidBed), from a finished run.

Per velocity step (window: the last 1.0 s of each 2 s step, OpenFOAM time):
  eps_h   = 1 - N V_p / (A H),  H = 2 <z_p> (a uniform bed on the floor; <z_p> from
            post/dem_monitor.csv, the mean particle height)
  eps_mid = 1 - <phi> over 0.25 H < z < 0.75 H of the solid-fraction profile (VTK snapshots,
            each sphere's volume cut exactly into 0.5 mm slabs)
  eps_RZ  = (U / u_i)^(1/n): Richardson & Zaki (1954), n = 4.45 Re_t^-0.1 (200 < Re_t < 500
            form, as issue 16 uses it), u_i = u_t 10^(-d/D) (wall effect), u_t the terminal
            velocity with Schiller & Naumann's drag (../../../shared/VALIDATION.md)
  dp      = rho (p_inlet - p_outlet) against W'/A = N V_p (rho_p - rho) g / A
  floor   = the particles' mean load on the floor wall (monitor column floor_Fz) over W';
            compared above 2 U_mf (Wen & Yu: U_mf = 0.0217 m/s)
  floor layer excess = phi of the first cell layer - phi of the second (above 2 U_mf)
  layers  = solid fraction per cell layer (same slab cut, slabs = the cell layers); the
            alternation measure is the second difference D_k = phi_k - (phi_k-1 + phi_k+1)/2
            of the time-mean profile over the layers inside 0.1 H .. 0.8 H; its noise is the
            standard error of D_k from 0.2 s block means (5 blocks); reported: rms(D_k) and
            rms(se_k); alternation beyond noise when rms(D_k) > 2 rms(se_k)
  imprint = a pattern of one cell's period (packed bands at the same place in every cell
            layer), which the cell-layer means cannot show: the 0.5 mm profile over the same
            layers folded by the position inside the layer, minus its mean; reported: its rms
            and the rms of its standard error from the 0.2 s blocks; beyond noise when the rms
            exceeds twice that
  noise   = sd of dp(t) - its 50 ms centred running mean, over W'/A, and the lag-1
            autocorrelation of that high-passed series (consecutive fluid steps)
Writes post/profile_<U>.dat, post/layers_<U>.dat, post/summary.dat, post/side.dat and prints
figure lines. Usage: figures.py LABEL (2d or 3d, optionally -SETTINGS: the mesh and the name in the
figure lines).
"""
import base64
import glob
import math
import os
import re
import struct
import sys

MESH = sys.argv[1] if len(sys.argv) > 1 else "2d"
D = 0.002
R = D / 2
RHO_P = 2500.0
RHO = 1000.0
NU = 1e-6
G = 9.81
WIDTH = 0.024
A = WIDTH * WIDTH
VP = math.pi / 6 * D ** 3
STEPS = [(0.04, 1.0, 2.0), (0.07, 3.0, 4.0), (0.11, 5.0, 6.0)]
# Allrun SCREEN=U: one velocity from rest for 1.5 s, figures over its last 0.75 s
if os.environ.get("LIQUIDBED_SCREEN"):
    STEPS = [(float(os.environ["LIQUIDBED_SCREEN"]), 0.75, 1.5)]
# Allrun SHIFT=MM: the mesh (its cell layers) starts MM millimetres below the floor
Z0 = -float(os.environ.get("LIQUIDBED_SHIFT_MM", "0") or 0) / 1000
DEM_T0 = 0.3  # DEM time of OpenFOAM's t = 0 (the settled bed's restart)
BIN = 0.0005
TOL_RZ = 0.03


def read_dat(path):
    rows = []
    with open(path) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            rows.append([float(x) for x in line.split()])
    return rows


def terminal_velocity_sn():
    """u_t with Schiller-Naumann Cd, by fixed-point iteration."""
    u = 0.1
    for _ in range(200):
        re_t = u * D / NU
        cd = max(0.44, 24 / re_t * (1 + 0.15 * re_t ** 0.687))
        u = math.sqrt(4 * (RHO_P - RHO) * G * D / (3 * cd * RHO))
    return u


def cap(h):
    """Volume of a sphere of radius R below height h above its lowest point."""
    h = min(max(h, 0.0), 2 * R)
    return math.pi * h * h * (3 * R - h) / 3


def slab_fraction(zs, edges):
    """Solid fraction per slab [edges[k], edges[k+1]] of the spheres centred at heights zs."""
    n = len(edges) - 1
    v = [0.0] * n
    dz = edges[1] - edges[0]
    for z in zs:
        lo = z - R
        k0 = max(0, int((lo - edges[0]) / dz))
        k = k0
        while k < n and edges[k] < z + R:
            v[k] += cap(edges[k + 1] - lo) - cap(edges[k] - lo)
            k += 1
    return [x / (A * dz) for x in v]


def read_vtu(path):
    """Particle z and velocity magnitude from a foamdem particles_*.vtu (base64, UInt64 headers)."""
    txt = open(path).read()

    def array(start_tag_re):
        m = re.search(start_tag_re + r'[^>]*>([^<]*)<', txt)
        raw = base64.b64decode(m.group(1).strip())
        nbytes = struct.unpack("<Q", raw[:8])[0]
        return struct.unpack("<%dd" % (nbytes // 8), raw[8:8 + nbytes])

    pts = array(r'<Points><DataArray type="Float64"')
    vel = array(r'<DataArray type="Float64" Name="velocity"')
    x = pts[0::3]
    z = pts[2::3]
    vmag = [math.sqrt(vel[3 * i] ** 2 + vel[3 * i + 1] ** 2 + vel[3 * i + 2] ** 2)
            for i in range(len(z))]
    return x, z, vmag, pts[1::3]


def snapshots():
    """(OpenFOAM time, path) of the VTK snapshots, from VTK/particles.pvd."""
    out = []
    pvd = open("VTK/particles.pvd").read()
    for t, f in re.findall(r'timestep="([^"]+)"[^>]*file="([^"]+)"', pvd):
        out.append((float(t) - DEM_T0, os.path.join("VTK", f)))
    return out


def mesh_layers():
    n = {"2d": 30, "3d": 20}[MESH.split("-")[0]]
    return 0.12 / n


def mean(a):
    return sum(a) / len(a) if a else float("nan")


def figure(name, value, unit, ref, source, tol, ok):
    print("figure: liquidBed/%s/%s = %s %s; reference %s (%s); tolerance %s; %s"
          % (MESH, name, value, unit, ref, source, tol, "pass" if ok else "MISS"))


def main():
    os.makedirs("post", exist_ok=True)
    pin = read_dat(glob.glob("postProcessing/inletValues/*/surfaceFieldValue.dat")[0])
    pout = read_dat(glob.glob("postProcessing/outletValues/*/surfaceFieldValue.dat")[0])
    po = {round(r[0], 9): r[1] for r in pout}
    dp = [(r[0], RHO * (r[1] - po[round(r[0], 9)])) for r in pin if round(r[0], 9) in po]
    with open("post/dp.dat", "w") as f:
        for t, v in dp:
            f.write("%.6f %.6g\n" % (t, v))

    with open("post/dem_monitor.csv") as f:
        head = f.readline().strip().split(",")
        mon = [[float(x) for x in line.split(",")] for line in f if line.strip()]
    iz = head.index("mean_z")
    ifl = head.index("floor_Fz")
    n_part = int(mon[-1][head.index("particles")])
    wbuoy = n_part * VP * (RHO_P - RHO) * G
    wa = wbuoy / A

    u_t = terminal_velocity_sn()
    re_t = u_t * D / NU
    n_rz = 4.45 * re_t ** -0.1
    u_i = u_t * 10 ** (-D / WIDTH)
    # Wen & Yu: Re_mf = sqrt(33.7^2 + 0.0408 Ar) - 33.7
    ar = RHO * (RHO_P - RHO) * G * D ** 3 / (RHO * NU) ** 2
    u_mf = (math.sqrt(33.7 ** 2 + 0.0408 * ar) - 33.7) * NU / D

    snaps = snapshots()
    dz_cell = mesh_layers()
    # the 0.5 mm slabs start at the mesh's bottom, so that each cell layer holds whole slabs
    fine = [Z0 + i * BIN for i in range(int(round(0.12 / BIN)) + 1)]
    cells = [Z0 + i * dz_cell for i in range(int(round(0.12 / dz_cell)) + 1)]
    summary = []
    all_ok = True
    for (u, t0, t1) in STEPS:
        tag = "%.2f" % u
        # bed height and floor load from the monitor
        rows = [r for r in mon if t0 <= r[0] - DEM_T0 <= t1]
        h = 2 * mean([r[iz] for r in rows])
        eps_h = 1 - n_part * VP / (A * h)
        floor = abs(mean([r[ifl] for r in rows])) / wbuoy
        # profiles from the snapshots
        snap = [(t, p) for (t, p) in snaps if t0 <= t <= t1 + 1e-9]
        prof = [0.0] * (len(fine) - 1)
        lay_series, fine_series = [], []
        for _, p in snap:
            _, z, _, _ = read_vtu(p)
            pf = slab_fraction(z, fine)
            fine_series.append(pf)
            prof = [a + b / len(snap) for a, b in zip(prof, pf)]
            lay_series.append(slab_fraction(z, cells))
        lay = [mean([s[k] for s in lay_series]) for k in range(len(cells) - 1)]
        with open("post/profile_%s.dat" % tag, "w") as f:
            for k, v in enumerate(prof):
                f.write("%.5f %.5f\n" % (0.5 * (fine[k] + fine[k + 1]), v))
        with open("post/layers_%s.dat" % tag, "w") as f:
            for k, v in enumerate(lay):
                # as a step line: the layer's value at its bottom and top face
                f.write("%.5f %.5f\n%.5f %.5f\n" % (cells[k], v, cells[k + 1], v))
        mid = [v for k, v in enumerate(prof) if 0.25 * h <= 0.5 * (fine[k] + fine[k + 1]) <= 0.75 * h]
        eps_mid = 1 - mean(mid)
        # alternation of the cell-layer profile in the fluidised part
        inner = [k for k in range(1, len(cells) - 2)
                 if cells[k - 1] >= 0.1 * h - 1e-12 and cells[k + 2] <= 0.8 * h + 1e-12]
        nb = 5
        blocks = [lay_series[i * len(lay_series) // nb:(i + 1) * len(lay_series) // nb]
                  for i in range(nb)]
        dk, sek = [], []
        for k in inner:
            def d2(s):
                return s[k] - 0.5 * (s[k - 1] + s[k + 1])
            dk.append(d2(lay))
            bm = [mean([d2(s) for s in b]) for b in blocks if b]
            m = mean(bm)
            sek.append(math.sqrt(sum((x - m) ** 2 for x in bm) / (len(bm) - 1) / len(bm)))
        alt = math.sqrt(mean([x * x for x in dk])) if dk else float("nan")
        noise = math.sqrt(mean([x * x for x in sek])) if sek else float("nan")
        # the sub-cell imprint: the 0.5 mm profile folded by the position inside its cell layer,
        # over the same layers; a pattern of one cell's period, which the cell-layer means cannot
        # show (each layer's mean is the same), leaves a folded profile that is not flat
        nph = int(round(dz_cell / BIN))
        def folded(pf):
            acc = [0.0] * nph
            for k in inner:
                for j in range(nph):
                    acc[j] += pf[k * nph + j] / len(inner)
            m = mean(acc)
            return [a - m for a in acc]
        if inner:
            fm = folded(prof)
            imprint = math.sqrt(mean([x * x for x in fm]))
            fblocks = [fine_series[i * len(fine_series) // nb:(i + 1) * len(fine_series) // nb]
                       for i in range(nb)]
            fb = [folded([mean([s[i] for s in b]) for i in range(len(prof))]) for b in fblocks if b]
            se = []
            for j in range(nph):
                bm = [f[j] for f in fb]
                m = mean(bm)
                se.append(math.sqrt(sum((x - m) ** 2 for x in bm) / (len(bm) - 1) / len(bm)))
            imprint_noise = math.sqrt(mean([x * x for x in se]))
        else:
            imprint, imprint_noise = float("nan"), float("nan")
        # pressure drop and its step-to-step noise
        w = [(t, v) for (t, v) in dp if t0 <= t <= t1]
        dpm = mean([v for _, v in w])
        half = 25  # 50 ms running mean at 1 ms fluid steps
        vals = [v for _, v in dp]
        idx = [i for i, (t, _) in enumerate(dp) if t0 <= t <= t1]
        hp = []
        for i in idx:
            lo, hi = max(0, i - half), min(len(vals), i + half + 1)
            hp.append(vals[i] - mean(vals[lo:hi]))
        sd = math.sqrt(mean([x * x for x in hp]))
        m = mean(hp)
        var = mean([(x - m) ** 2 for x in hp])
        lag1 = mean([(hp[i] - m) * (hp[i + 1] - m) for i in range(len(hp) - 1)]) / var
        eps_rz = (u / u_i) ** (1 / n_rz)
        summary.append((u, eps_h, eps_mid, eps_rz, (dpm - wa) / wa, floor, alt, noise, sd / wa, lag1, h,
                        imprint, imprint_noise))

        e1 = (eps_h - eps_rz) / eps_rz
        e2 = (eps_mid - eps_rz) / eps_rz
        ok1, ok2 = abs(e1) <= TOL_RZ, abs(e2) <= TOL_RZ
        figure("eps_height_U%s" % tag, "%.4f" % eps_h, "-", "%.4f" % eps_rz,
               "Richardson-Zaki n = %.3f, u_i = %.4f m/s" % (n_rz, u_i), "3%% (%+.1f%%)" % (100 * e1), ok1)
        figure("eps_midbed_U%s" % tag, "%.4f" % eps_mid, "-", "%.4f" % eps_rz,
               "Richardson-Zaki", "3%% (%+.1f%%)" % (100 * e2), ok2)
        e3 = (dpm - wa) / wa
        ok3 = abs(e3) <= 0.03
        figure("dp_U%s" % tag, "%.1f" % dpm, "Pa", "%.1f" % wa, "W'/A, buoyant weight over the area",
               "3%% (%+.1f%%)" % (100 * e3), ok3)
        above = u > 2 * u_mf
        okf = floor <= 0.01 if above else True
        figure("floor_load_U%s" % tag, "%.4f" % floor, "of W'", "0" if above else "-",
               "issue 16: at most 1% above 2 U_mf" if above else "below 2 U_mf: not compared",
               "0.01" if above else "none", okf) if above else \
            print("liquidBed/%s/floor_load_U%s = %.4f of W' (below 2 U_mf, not compared)" % (MESH, tag, floor))
        # the floor layer: no packed region the layer above has not (issue 16)
        excess = lay[0] - lay[1]
        if above:
            figure("floor_layer_excess_U%s" % tag, "%.3f" % excess, "(solid fraction, first cell layer - second)",
                   "0", "issue 16: no packed floor layer", "0.05", excess <= 0.05)
            all_ok = all_ok and excess <= 0.05
        oka = alt <= 2 * noise if dk else False
        figure("layer_alternation_U%s" % tag, "%.4f" % alt, "(rms second difference of cell-layer solid fraction)",
               "%.4f" % noise, "its standard error from 0.2 s blocks, %d layers" % len(dk), "2 x noise", oka)
        oki = imprint <= 2 * imprint_noise if inner else False
        figure("subcell_imprint_U%s" % tag, "%.4f" % imprint,
               "(rms of the 0.5 mm profile folded by the position inside its cell layer)",
               "%.4f" % imprint_noise, "its standard error from 0.2 s blocks, %d layers" % len(inner),
               "2 x noise", oki)
        okn = sd / wa < 0.05 and lag1 > -0.1
        figure("dp_step_noise_U%s" % tag, "%.4f" % (sd / wa), "of W'/A (lag-1 autocorrelation %.2f)" % lag1,
               "0.05", "issue 16", "< 0.05, lag-1 > -0.1", okn)
        all_ok = all_ok and ok1 and ok2 and ok3 and okf and oka and oki and okn
    with open("post/summary.dat", "w") as f:
        f.write("# U eps_h eps_mid eps_RZ dp_err floor alt alt_noise dp_noise lag1 H imprint imprint_noise\n")
        for s in summary:
            f.write(" ".join("%.5g" % x for x in s) + "\n")
    # the last snapshot, side view: x, z, |v|
    x, z, vm, _ = read_vtu(snaps[-1][1])
    with open("post/side.dat", "w") as f:
        for a, b, c in zip(x, z, vm):
            f.write("%.6f %.6f %.5f\n" % (a, b, c))
    # the three steps' last snapshots side by side
    for (u, t0, t1) in STEPS:
        snap = [p for (t, p) in snaps if t <= t1 + 1e-9]
        x, z, vm, _ = read_vtu(snap[-1])
        with open("post/side_%.2f.dat" % u, "w") as f:
            for a, b, c in zip(x, z, vm):
                f.write("%.6f %.6f %.5f\n" % (a, b, c))
    print("liquidBed/%s: %s" % (MESH, "all figures pass" if all_ok else "some figures MISS"))


if __name__ == "__main__":
    main()
