#!/usr/bin/env python3
"""The drag per particle by cell layer against Di Felice at the local voidage (README item 8).

Hypothesis tested (issue 16, the dense cap): the bed's top cell layer averages bed and clear
water, so its particles see too loose a voidage and too little drag, and sink onto the bed.

For the snapshots of the figures' window (figures.py's STEPS, LIQUIDBED_SCREEN and
LIQUIDBED_SHIFT_MM as there), per particle p:
  drag_p    = beta_p (u_f,p - v_p)_z       what the run gave (VTK drag_beta, fluid_velocity)
  eps_seen  = U_s / u_f,p,z                the voidage the drag saw (a 1-D bed: u_f = U_s / eps)
  eps_loc   = 1 - phi(z_p)                 phi the snapshot's solid fraction over one diameter
                                           centred on z_p (0.5 mm slabs, exact sphere cuts): the
                                           finer sampling, not tied to the cells
  drag_DF   = Di Felice at eps_loc with the slip U_s / eps_loc - v_p,z (the same formulas as
              src/coupling/forces/di_felice.rs)
and, per cell layer, the means of eps_seen, eps_loc, drag_p and drag_DF over W'_p (the buoyant
weight of one particle) and the ratio drag_p / drag_DF. Writes post/topcell_<U>.dat and prints
one line per layer holding particles; the top layer is the highest with at least 20 particles
per snapshot. Usage: topcell.py LABEL (as figures.py).
"""
import math
import os
import sys

import figures as fg

SLAB = 0.0005
HALF = 2  # slabs each side of the particle's: a window of 2.5 mm, about one diameter


def chi(re):
    return 3.7 - 0.65 * math.exp(-(1.5 - math.log10(re)) ** 2 / 2)


def di_felice(eps, slip):
    """Di Felice's drag [N] on one particle, interstitial slip (di_felice.rs)."""
    re = eps * fg.D * abs(slip) / fg.NU
    cd = (0.63 + 4.8 / math.sqrt(re)) ** 2
    return math.pi / 8 * cd * fg.RHO * fg.D ** 2 * eps ** (2 - chi(re)) * abs(slip) * slip


def read_fields(path):
    txt = open(path).read()
    import base64
    import re
    import struct

    def array(name):
        m = re.search(r'<DataArray type="Float64" Name="%s"[^>]*>([^<]*)<' % name, txt)
        raw = base64.b64decode(m.group(1).strip())
        n = struct.unpack("<Q", raw[:8])[0]
        return struct.unpack("<%dd" % (n // 8), raw[8:8 + n])

    m = re.search(r'<Points><DataArray type="Float64"[^>]*>([^<]*)<', txt)
    raw = base64.b64decode(m.group(1).strip())
    n = struct.unpack("<Q", raw[:8])[0]
    pts = struct.unpack("<%dd" % (n // 8), raw[8:8 + n])
    return pts[2::3], array("velocity")[2::3], array("fluid_velocity")[2::3], array("drag_beta")


def main():
    wp = fg.VP * (fg.RHO_P - fg.RHO) * fg.G
    dz = fg.mesh_layers()
    n_layers = int(round(0.12 / dz))
    edges = [fg.Z0 + i * SLAB for i in range(int(round(0.12 / SLAB)) + 1)]
    snaps = fg.snapshots()
    for (u, t0, t1) in fg.STEPS:
        snap = [p for (t, p) in snaps if t0 <= t <= t1 + 1e-9]
        acc = [[0, 0.0, 0.0, 0.0, 0.0, 0] for _ in range(n_layers)]
        for p in snap:
            z, vz, ufz, beta = read_fields(p)
            phi = fg.slab_fraction(z, edges)
            for i in range(len(z)):
                k = min(n_layers - 1, max(0, int((z[i] - fg.Z0) / dz)))
                j = min(len(phi) - 1, max(0, int((z[i] - fg.Z0) / SLAB)))
                win = phi[max(0, j - HALF):j + HALF + 1]
                eps_loc = max(1e-3, 1 - sum(win) / len(win))
                a = acc[k]
                a[0] += 1
                if ufz[i] > 0:  # (eps seen: where the fluid goes up, the 1-D estimate holds)
                    a[1] += u / ufz[i]
                    a[5] += 1
                a[2] += eps_loc
                a[3] += beta[i] * (ufz[i] - vz[i]) / wp
                a[4] += di_felice(eps_loc, u / eps_loc - vz[i]) / wp
        top = max(k for k in range(n_layers) if acc[k][0] >= 20 * len(snap))
        tag = "%.2f" % u
        with open("post/topcell_%s.dat" % tag, "w") as f:
            f.write("# layer z_lo z_hi particles/snapshot eps_seen eps_local drag/W'p DiFelice(eps_local)/W'p ratio\n")
            for k, a in enumerate(acc):
                if a[0] == 0:
                    continue
                n = a[0]
                row = (k, fg.Z0 + k * dz, fg.Z0 + (k + 1) * dz, n / len(snap), a[1] / max(1, a[5]), a[2] / n,
                       a[3] / n, a[4] / n, a[3] / a[4])
                f.write("%d %.4f %.4f %.1f %.4f %.4f %.4f %.4f %.4f\n" % row)
                print("liquidBed/%s/topcell U %s layer %d [%.0f, %.0f] mm%s: %.1f particles, eps seen "
                      "%.3f, local %.3f; drag %.3f W'p, Di Felice at the local eps %.3f W'p; ratio %.3f"
                      % ((fg.MESH, tag, k, 1000 * row[1], 1000 * row[2], " (top)" if k == top else "")
                         + row[3:]))


if __name__ == "__main__":
    fg.MESH = sys.argv[1] if len(sys.argv) > 1 else "2d"
    os.makedirs("post", exist_ok=True)
    main()
