"""Particle pressures of one frame against depth, with the hydrostatic references.

usage: pressure_depth.py FRAME.csv OUT.png TIME RHO0 G H NAME   (H: the column height, rho0 g H the scale)
FRAME.csv (written by kickscope render): x, y, depth (below the top particle of the particle's cell
column), pressure, column_weight_pressure (the EOS-free reference of docs/physics.md: g times the mass above).
"""
import csv
import math
import sys

from plot_common import plt, save


def main(frame_csv, out_png, time, rho0, g, height, name):
    time, rho0, g, height = float(time), float(rho0), float(g), float(height)
    with open(frame_csv) as f:
        rows = list(csv.DictReader(f))
    depth = [float(r["depth"]) for r in rows]
    pressure = [float(r["pressure"]) for r in rows]
    reference = [float(r["column_weight_pressure"]) for r in rows]
    scale = rho0 * g * height  # as the pressure_noise probe normalises its hydrostatic_error
    rms = math.sqrt(sum((p - q) ** 2 for p, q in zip(pressure, reference)) / max(1, len(rows))) / scale
    figure, axes = plt.subplots(figsize=(6.4, 5.2), layout="constrained")
    axes.scatter([p / 1e3 for p in pressure], depth, s=2, color="tab:blue", alpha=0.5, linewidths=0,
                 label="particle pressure")
    axes.scatter([q / 1e3 for q in reference], depth, s=1, color="tab:orange", linewidths=0,
                 label="column weight: g x mass above, per particle")
    d_max = max(depth + [0.0])
    axes.plot([0.0, rho0 * g * d_max / 1e3], [0.0, d_max], color="black", linestyle="--", linewidth=1.0,
              label="rho0 g depth (incompressible, at rest)")
    axes.invert_yaxis()
    axes.set_xlabel("pressure (kPa)")
    axes.set_ylabel("depth below the column's top particle (m)")
    axes.set_title(f"{name}, t = {time:.3f} s: RMS(P - column weight) = {rms:.3g} rho0 g H", fontsize=10)
    axes.legend(fontsize=8, loc="best", markerscale=6)
    axes.grid(alpha=0.3)
    save(figure, out_png)


if __name__ == "__main__":
    main(*sys.argv[1:8])
