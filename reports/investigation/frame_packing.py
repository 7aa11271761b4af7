#!/usr/bin/env python3
"""How well the particles of a 2D kickscope run fill their volumes, and how rough the pressure is from cell
to cell, read from the run's HDF5 frames (reports/kinematic-anomaly.md, mechanism C).

    python3 reports/investigation/frame_packing.py RUN_DIR [RUN_DIR ...] [--times 1 2.5 5]

For the frame nearest each time:
  phi     the volume fraction the particles claim at the nodes, phi_i = sum_p w_ip J_p V0_p / h^2 with the
          quadratic B-spline (V0 = m / rho0), over the interior nodes: three or more nodes from the walls,
          every node within two at least 0.8 full. Its mean (1 when the particles fill what their volumes
          say) and its standard deviation (the irregularity of the arrangement).
  d2P     the RMS second difference of the cell-mean particle pressure between horizontal and between
          vertical neighbours, over cells with at least two particles whose four neighbours have too, in
          units of rho0 g H (H the initial column height, as the run metrics use).
The grid and the material are read from the run's summary.json.
"""
import argparse
import json
import pathlib

import h5py
import numpy as np


def quadratic_bspline(r):
    r = np.abs(r)
    return np.where(r < 0.5, 0.75 - r * r, np.where(r < 1.5, 0.5 * (1.5 - r) ** 2, 0.0))


def nodal_fill(x, claimed_volume, h, nodes):
    phi = np.zeros(nodes)
    nearest = np.round(x / h).astype(int)
    for di in (-1, 0, 1):
        for dj in (-1, 0, 1):
            i, j = nearest[:, 0] + di, nearest[:, 1] + dj
            w = quadratic_bspline(x[:, 0] / h - i) * quadratic_bspline(x[:, 1] / h - j)
            inside = (i >= 0) & (i < nodes[0]) & (j >= 0) & (j < nodes[1])
            np.add.at(phi, (i[inside], j[inside]), w[inside] * claimed_volume[inside])
    return phi / (h * h)


def interior(phi):
    keep = np.zeros_like(phi, dtype=bool)
    for i in range(3, phi.shape[0] - 3):
        for j in range(3, phi.shape[1] - 3):
            keep[i, j] = phi[i - 2:i + 3, j - 2:j + 3].min() > 0.8
    return keep


def pressure_roughness(x, pressure, h, cells, scale):
    c = np.floor(x / h).astype(int)
    total, count = np.zeros(cells), np.zeros(cells)
    np.add.at(total, (c[:, 0], c[:, 1]), pressure)
    np.add.at(count, (c[:, 0], c[:, 1]), 1)
    mean = np.where(count > 0, total / np.maximum(count, 1), np.nan)
    ok = count >= 2
    core = ok[1:-1, 1:-1] & ok[:-2, 1:-1] & ok[2:, 1:-1] & ok[1:-1, :-2] & ok[1:-1, 2:]
    horizontal = mean[1:-1, 1:-1] - 0.5 * (mean[:-2, 1:-1] + mean[2:, 1:-1])
    vertical = mean[1:-1, 1:-1] - 0.5 * (mean[1:-1, :-2] + mean[1:-1, 2:])
    rms = lambda d: np.sqrt(np.mean(d[core] ** 2)) / scale
    return rms(horizontal), rms(vertical)


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("runs", nargs="+", type=pathlib.Path)
    parser.add_argument("--times", nargs="+", type=float, default=[1.0, 2.5, 5.0])
    args = parser.parse_args()
    for run in args.runs:
        scene = json.loads((run / "summary.json").read_text())["scene"]
        h = scene["domain"]["cell_size"]
        size = np.array(scene["domain"]["size"])
        rho0 = scene["materials"]["water"]["density"]
        g = abs(scene["gravity"][-1])
        height = max(body["max"][-1] for body in scene["bodies"])
        cells = tuple(np.round(size / h).astype(int))
        nodes = tuple(n + 1 for n in cells)
        with h5py.File(run / "frames.h5", "r") as f:
            frames = f["frames"]
            times = {key: frames[key].attrs["time"] for key in frames}
            lines = []
            for wanted in args.times:
                key = min(times, key=lambda k: abs(times[k] - wanted))
                frame = frames[key]
                x, mass, J = frame["position"][:], frame["mass"][:], frame["J"][:]
                phi = nodal_fill(x, J * mass / rho0, h, nodes)
                values = phi[interior(phi)]
                d2h, d2v = pressure_roughness(x, frame["pressure"][:], h, cells, rho0 * g * height)
                lines.append(f"  t = {times[key]:.2f} s: phi mean {values.mean():.4f} std {values.std():.4f} "
                             f"({values.size} nodes); d2P horizontal {d2h:.3f} vertical {d2v:.3f} rho0 g H")
        print(run)
        print("\n".join(lines))


if __name__ == "__main__":
    main()
