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
    curves = {
        "kinetic": (kinetic, "tab:blue"),
        "gravitational - its initial value": ([g - gravity[0] for g in gravity], "tab:green"),
        "stored (EOS)": (stored, "tab:orange"),
        "dissipated D (viscosity)": (dissipated, "tab:purple"),
        "budget E + D - E0 (0 if exact)": ([e + d - e0 for e, d in zip(total, dissipated)], "black"),
    }
    for label, (values, colour) in curves.items():
        axes.plot(t, values, label=label, color=colour, linewidth=1.6 if colour == "black" else 1.2)
    kicks = [e for e in events if e["level"] == "kick"]
    for i, kick in enumerate(kicks):
        axes.axvline(kick["time"], color="red", linestyle="--", linewidth=1.0,
                     label="kick events" if i == 0 else None)
    fatal = [e for e in events if e["level"] == "fatal"]
    for i, event in enumerate(fatal):
        axes.axvline(event["time"], color="darkred", linestyle=":", linewidth=1.4,
                     label="fatal events (blow-up)" if i == 0 else None)
    # A blow-up's last steps reach energies orders of magnitude above the run's: keep the scale of the run
    # before its first fatal event and say what went off the scale.
    curves = [values for values, _ in curves.values()]
    end = next((e["time"] for e in fatal), None)
    before = [i for i, time in enumerate(t) if end is None or time < end]
    if end is not None and before:
        low = min(min(c[i] for i in before) for c in curves)
        high = max(max(c[i] for i in before) for c in curves)
        peak = max(max(abs(v) for v in c) for c in curves)
        pad = 0.15 * max(high - low, 1e-9)
        if peak > high + 3 * pad or -peak < low - 3 * pad:
            axes.set_ylim(low - pad, high + pad)
            axes.text(0.01, 0.97, f"off the scale after t = {end:.4g} s: up to {peak:.3g} J/m",
                      transform=axes.transAxes, fontsize=8, color="darkred", va="top")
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
