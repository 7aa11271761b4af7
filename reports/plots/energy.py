"""Energy terms of a run against time, with its kick events marked.

usage: energy.py RUN_DIR OUT.png   (reads RUN_DIR/series.csv, events.jsonl, summary.json)
"""
import csv
import json
import sys

from plot_common import plt, save


def main(run_dir, out_png):
    with open(f"{run_dir}/series.csv") as f:
        rows = list(csv.DictReader(f))
    with open(f"{run_dir}/summary.json") as f:
        summary = json.load(f)
    events = []
    with open(f"{run_dir}/events.jsonl") as f:
        events = [json.loads(line) for line in f if line.strip()]
    column = lambda name: [float(r[name]) for r in rows]
    t = column("time")
    kinetic, gravity, stored = column("kinetic_energy"), column("gravitational_energy"), column("stored_energy")
    dissipated, total = column("dissipated_energy"), column("total_energy")
    e0 = total[0]
    figure, axes = plt.subplots(figsize=(8, 4.8), layout="constrained")
    axes.plot(t, kinetic, label="kinetic", color="tab:blue")
    axes.plot(t, [g - gravity[0] for g in gravity], label="gravitational - its initial value", color="tab:green")
    axes.plot(t, stored, label="stored (EOS)", color="tab:orange")
    axes.plot(t, dissipated, label="dissipated D (viscosity)", color="tab:purple")
    axes.plot(t, [e + d - e0 for e, d in zip(total, dissipated)], label="budget E + D - E0 (0 if exact)",
              color="black", linewidth=1.6)
    kicks = [e for e in events if e["level"] == "kick"]
    for i, kick in enumerate(kicks):
        axes.axvline(kick["time"], color="red", linestyle="--", linewidth=1.0,
                     label="kick events" if i == 0 else None)
    fatal = [e for e in events if e["level"] == "fatal"]
    for i, event in enumerate(fatal):
        axes.axvline(event["time"], color="darkred", linestyle=":", linewidth=1.4,
                     label="fatal events (blow-up)" if i == 0 else None)
    axes.axhline(0.0, color="grey", linewidth=0.5)
    axes.set_xlabel("time (s)")
    axes.set_ylabel("energy per metre of thickness (J/m)")
    scene = summary["scene"]
    axes.set_title(f"{scene['name']}: energy terms, {summary['status']} at t = {summary['time']:.3g} s, "
                   f"{len(kicks)} kick(s)", fontsize=10)
    axes.set_xlim(t[0], t[-1] if t[-1] > t[0] else t[0] + 1e-9)
    axes.legend(fontsize=8, loc="best")
    axes.grid(alpha=0.3)
    save(figure, out_png)


if __name__ == "__main__":
    main(*sys.argv[1:3])
