#!/usr/bin/env python3
"""Plots a probebake_bench CSV (--csv): bake time against measured error per probe, and bake time
against face size with its fitted growth exponent. Usage: plot_speed_error.py CSV OUTDIR"""
import csv
import math
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402


def main():
    rows = list(csv.DictReader(open(sys.argv[1])))
    out = sys.argv[2]
    os.makedirs(out, exist_ok=True)
    probes = sorted({r["probe"] for r in rows if r["method"] != "face_size"})
    phong = sorted({r["method"].split(":")[0] for r in rows if r["method"].startswith("phong")})
    nrows = 2 if phong else 1
    fig, axes = plt.subplots(nrows, len(probes), figsize=(6.2 * len(probes), 4.8 * nrows),
                             squeeze=False)

    def panel(ax, mine, styles, xlabel, title, ref_method):
        for n, (method, (style, colour, label)) in enumerate(styles.items()):
            pts = [r for r in mine if r["method"] == method and float(r["worst_level_err"]) > 0]
            if not pts:
                continue
            xs = [float(r["ms"]) / 1000.0 for r in pts]
            ys = [float(r["worst_level_err"]) for r in pts]
            ax.plot(xs, ys, style, color=colour, label=label)
            if len(pts) > 1:
                for r, x, y in zip(pts, xs, ys):
                    ax.annotate("%g" % float(r["param"]), (x, y), textcoords="offset points",
                                xytext=(5, 4) if n % 2 == 0 else (5, -11), fontsize=7,
                                color=colour)
        ref = [r for r in mine if r["method"] == ref_method]
        if ref:
            ax.axvline(float(ref[0]["ms"]) / 1000.0, color="grey", linestyle=":",
                       label="float64 reference (its time)")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("worst level, relative RMS vs float64")
        ax.set_title(title)
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)

    for k, probe in enumerate(probes):
        mine = [r for r in rows if r["probe"] == probe]
        panel(axes[0][k], mine,
              {"hierarchical": ("o-", "tab:blue", "hierarchical, tolerance"),
               "cmgen": ("s--", "tab:red", "cmgen 1.9, samples"),
               "brute_force": ("D", "tab:green", "brute_force")},
              "bake time, s (GGX 256 + 5 levels, irradiance 32, SH 3)", probe + ", GGX",
              "reference")
        for chain in phong:
            face = chain[len("phong"):]
            panel(axes[1][k], mine,
                  {chain + ":phong": ("o-", "tab:blue", "phong, tolerance"),
                   chain + ":bent_phong": ("^-", "tab:purple", "bent_phong, tolerance"),
                   chain + ":box": ("s", "tab:orange", "box"),
                   chain + ":gaussian": ("v", "tab:brown", "gaussian")},
                  "chain time, s (resolution-matched Phong chain, source %sx%sx6)" % (face, face),
                  probe + ", Phong family", chain + ":reference")
    fig.tight_layout()
    fig.savefig(os.path.join(out, "speed_error.png"), dpi=110)

    sizes = [r for r in rows if r["method"] == "face_size"]
    if sizes:
        xs = [float(r["param"]) for r in sizes]
        ys = [float(r["ms"]) for r in sizes]
        big = [(x, y) for x, y in zip(xs, ys) if x >= 256] or list(zip(xs, ys))
        lx = [math.log(x) for x, _ in big]
        ly = [math.log(y) for _, y in big]
        mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
        slope = sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)
        fig, ax = plt.subplots(figsize=(6.2, 4.6))
        ax.plot(xs, ys, "o-", label="%s, default budgets" % sizes[0]["probe"])
        fit = [math.exp(my + slope * (math.log(x) - mx)) for x in xs]
        ax.plot(xs, fit, ":", color="grey", label="fit (faces >= 256): face^%.2f" % slope)
        ax.set_xscale("log", base=2)
        ax.set_yscale("log")
        ax.set_xlabel("face size (chain down to 8, irradiance 32, SH 3)")
        ax.set_ylabel("bake time, ms")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(os.path.join(out, "cost_vs_face_size.png"), dpi=110)
        print("growth exponent %.2f" % slope)


if __name__ == "__main__":
    main()
