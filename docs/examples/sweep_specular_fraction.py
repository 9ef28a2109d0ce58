"""Δ = E_pol/E_sca − 1 in the paper's room as the specular fraction a goes
from 0 to 1: at the centre of the floor (x = 0.5) and near a wall (x = 0.1),
physical Fresnel, with 2-SE error bars.  The figure is docs/img/delta_vs_a.png.

    python3 docs/examples/sweep_specular_fraction.py [--photons N] [--out FILE]
"""
import argparse

import matplotlib
matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import polmc

ap = argparse.ArgumentParser()
ap.add_argument("--photons", type=int, default=200000)
ap.add_argument("--out", default="delta_vs_a.png")
args = ap.parse_args()

a_values = np.linspace(0, 1, 11)
rows = []
for a in a_values:
    scene = polmc.Scene.default().set("materials.paper.specular_fraction", float(a))
    r = polmc.run(scene, photons=args.photons, seed=1, progress=False)
    d = r.detectors
    i5, i1 = d.index("x0.5"), d.index("x0.1")
    rows.append((d.delta[i5], d.delta_se[i5], d.delta[i1], d.delta_se[i1]))
    print("a = %.1f: delta(x0.5) = %+.5f %% +- %.2g %%, delta(x0.1) = %+.5f %% +- %.2g %%"
          % (a, 100 * rows[-1][0], 100 * rows[-1][1], 100 * rows[-1][2], 100 * rows[-1][3]))
v = 100 * np.nan_to_num(np.array(rows))   # Δ = 0 exactly at a = 0 (no specular face)

fig, ax = plt.subplots(figsize=(6.4, 4))
ax.errorbar(a_values, v[:, 0], yerr=2 * v[:, 1], marker="o", capsize=3, label="centre, x = 0.5")
ax.errorbar(a_values, v[:, 2], yerr=2 * v[:, 3], marker="s", capsize=3, label="near a wall, x = 0.1")
ax.axhline(0, color="grey", lw=0.8)
ax.set_xlabel("specular fraction a")
ax.set_ylabel("Δ = E_pol/E_sca − 1  [%]")
ax.set_title("The paper's room, physical Fresnel (n = 1.5), %d histories each" % args.photons)
ax.legend()
fig.tight_layout()
fig.savefig(args.out, dpi=110)
print("wrote", args.out)
