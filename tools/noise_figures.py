#!/usr/bin/python3
"""noise_figures: the crossover figures of issue #24 from a `pupilxt rank --magnitudes` document.

Run:  /usr/bin/python3 tools/noise_figures.py RANK.json [-o PREFIX]

Prints the winner at each magnitude (length, positions, worst total error, verified) and whether the
winner's length is non-increasing as the target gets fainter; with matplotlib, writes
PREFIX-total.png (the worst total error sqrt(bias^2 + sigma^2) against magnitude for every layout of
the Pareto front of length against worst delta V^2, the winners marked) and PREFIX-crossover.png (per
baseline of the ranking's layouts, the magnitude at which sigma(V^2) equals its bias).
"""
import argparse
import json
import sys


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("rank_json")
    parser.add_argument("-o", "--output", default="noise", help="prefix of the PNG files")
    args = parser.parse_args()
    with open(args.rank_json, encoding="utf-8") as f:
        doc = json.load(f)
    if "detector" not in doc or not doc["detector"].get("winners"):
        sys.exit("noise_figures: %s has no detector winners (run rank with --magnitudes)" % args.rank_json)
    winners = doc["detector"]["winners"]
    magnitudes = doc["detector"]["magnitudes"]
    print("magnitude  length  worst total   worst sigma   worst dV2     verified  positions")
    for w in winners:
        print("%9g  %6g  %.4e    %.4e    %.4e    %-8s  %s" % (w["magnitude"], w["length"], w["worst_total_error"],
                                                            w["worst_sigma_v2"], w["worst_delta_v2"], w["verified"],
                                                            ",".join("%g" % p for p in w["positions"])))
    lengths = [w["length"] for w in winners]
    increases = [(winners[k]["magnitude"], lengths[k], lengths[k + 1]) for k in range(len(lengths) - 1)
                 if lengths[k + 1] > lengths[k]]
    print("winner's length non-increasing as the target gets fainter: %s%s" % (
        "yes" if not increases else "no", "" if not increases else " (at %s)" % increases))
    try:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        print("matplotlib not installed: no figures")
        return
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for entry in doc["pareto"]:
        label = "L %g: %s" % (entry["length"], ",".join("%g" % p for p in entry["positions"]))
        ax.semilogy(magnitudes, entry["total_error_at_magnitudes"], marker=".", label=label)
    ax.semilogy([w["magnitude"] for w in winners], [w["worst_total_error"] for w in winners], "k*", ms=10,
                label="winner at each magnitude")
    band = doc["detector"]["detector"]["band"]
    ax.set_xlabel("%s magnitude" % band)
    ax.set_ylabel("worst total error sqrt(bias$^2$ + $\\sigma^2$) of V$^2$")
    ax.set_title("Pareto front's layouts: total error against magnitude")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.output + "-total.png", dpi=120)
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for entry in doc["ranking"]:
        rows = entry["detector"]["baselines"]
        points = [(r["spatial_frequency"], r["crossover_magnitude"]) for r in rows if r["crossover_magnitude"] is not None]
        if points:
            ax.plot(*zip(*points), marker="o", ls="", label="L %g: %s" % (entry["length"], ",".join(
                "%g" % p for p in entry["layout"]["positions"])))
    ax.set_xlabel("baseline, beam diameters")
    ax.set_ylabel("crossover magnitude (sigma = |bias|)")
    ax.set_title("Crossover magnitudes of the ranking's layouts")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.output + "-crossover.png", dpi=120)
    print("wrote %s-total.png and %s-crossover.png" % (args.output, args.output))


if __name__ == "__main__":
    main()
