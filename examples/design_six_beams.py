#!/usr/bin/python3
"""Design a 6-beam image-plane combiner with pupilxt from Python.

Searches the 6-beam layouts whose beams clear a stop of beta = 2 beam diameters (from the
shortest such layout up to the shortest crosstalk-resilient one), ranks them by their worst
crosstalk delta V^2 in the paper's MROI worst case, and saves two PNGs: the Pareto front (length
against worst delta V^2) and the delta V^2 per baseline, split into the leaks of the DC term, of
the other baselines and of the mirrored terms, of the best layout and of the shortest layout on the
Pareto front (verified by the full 6-beam simulation).

    PYTHONPATH=build/python /usr/bin/python3 examples/design_six_beams.py [--out DIR] [--small]

Sampling: by default a reduced one (48 px pupil, 400 realisations in 4 bins): about 6 seconds on
two cores (measured with an empty cache); the paper's size is --paper (120 px, 10,000 realisations:
several minutes; the screening curves are cached in ~/.cache/pupilxt). --small (or
PUPILXT_EXAMPLE_SMALL=1) is the CI size (16 px, 8 realisations): numbers too coarse to design with.
--check (as ctest's python_example runs it) then reads each PNG back and fails unless it exists, is
of a plausible size and is not one uniform colour.
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

import pupilxt  # noqa: E402


def draw_breakdown(axes, evaluation, what):
    """Stacked bars per baseline: the DC term's leak, the other baselines', the mirrored terms'."""
    baselines = evaluation.baselines
    labels = ["%d-%d\n%g" % (b.beam_i, b.beam_j, b.spatial_frequency) for b in baselines]
    dc = np.array([b.dc for b in baselines])
    others = np.array([sum(t.delta_v2 for t in b.baselines) for b in baselines])
    mirrored = np.array([sum(t.delta_v2 for t in b.mirrored) for b in baselines])
    x = np.arange(len(labels))
    axes.bar(x, dc, label="DC term", color="C0")
    axes.bar(x, others, bottom=dc, label="other baselines", color="C1")
    axes.bar(x, mirrored, bottom=dc + others, label="mirrored terms", color="C2")
    axes.set_xticks(x, labels, fontsize=7)
    axes.set_xlabel("baseline (beams, separation in beam diameters)")
    axes.set_title("%s: %s (%s, worst %.2e)" % (what, ",".join("%g" % p for p in evaluation.layout.positions),
                                               evaluation.method, evaluation.worst["delta_v2"]), fontsize=9)
    axes.legend(fontsize=8)


def check_png(path, min_bytes=5000):
    """Fail (SystemExit) unless ``path`` is a PNG of plausible size whose pixels are not all one colour."""
    import matplotlib.image as mpimg

    if not os.path.isfile(path):
        raise SystemExit("check: %s was not written" % path)
    size = os.path.getsize(path)
    pixels = mpimg.imread(path)
    if size < min_bytes or pixels.ndim != 3 or min(pixels.shape[:2]) < 200:
        raise SystemExit("check: %s is implausible (%d bytes, %s pixels)" % (path, size, pixels.shape))
    spread = float(pixels[..., :3].std())
    if not spread > 0:
        raise SystemExit("check: %s is blank (one uniform colour)" % path)
    print("check: %s ok (%d bytes, %dx%d px, pixel std %.3f)" % (path, size, pixels.shape[1], pixels.shape[0], spread))


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", default=".", help="folder for the PNGs (default: here)")
    size = parser.add_mutually_exclusive_group()
    size.add_argument("--small", action="store_true", help="CI size: 16 px pupil, 8 realisations")
    size.add_argument("--paper", action="store_true", help="the paper's size: 120 px, 10,000 realisations")
    parser.add_argument("--progress", action="store_true", help="show progress")
    parser.add_argument("--check", action="store_true",
                        help="read the PNGs back: fail unless each exists, is of plausible size and is not blank")
    arguments = parser.parse_args()
    small = arguments.small or os.environ.get("PUPILXT_EXAMPLE_SMALL") == "1"

    if arguments.paper:
        sampling = pupilxt.Sampling()
    elif small:
        sampling = pupilxt.Sampling(pupil_px=16, realisations=8, bins=2)
    else:
        sampling = pupilxt.Sampling(pupil_px=48, realisations=400, bins=4)
    stop = 2.0  # beta: stop diameter in beam diameters
    condition = pupilxt.Condition.mroi_worst_case()  # alpha 3.14, beta 2, delta 0.446, gamma 1.29
    assert condition.beta == stop

    shortest = pupilxt.search(6, min_spacing=stop)
    print("shortest 6-beam layouts clearing beta = %g: length %g d, %d layouts"
          % (stop, shortest.optimal_length, len(shortest.layouts)))

    result = pupilxt.rank(beams=6, min_spacing=stop, conditions=[condition], sampling=sampling,
                          top=10, verify=1, cache=not small, progress=arguments.progress)
    print(result.brief_report())

    os.makedirs(arguments.out, exist_ok=True)
    # The Pareto front: every candidate's length against its worst delta V^2.
    lengths = np.array([c.layout.length for c in result.all])
    worst = np.array([c.worst_delta_v2 for c in result.all])
    front = sorted(result.pareto, key=lambda c: c.layout.length)
    figure, axes = plt.subplots(figsize=(6, 4))
    axes.scatter(lengths, worst, s=12, color="0.6", label="candidates")
    axes.plot([c.layout.length for c in front], [c.worst_delta_v2 for c in front], "o-",
              color="C3", label="Pareto front")
    axes.set_xlabel("layout length (beam diameters)")
    axes.set_ylabel(r"worst $\Delta V^2$ (MROI worst case)")
    axes.set_yscale("symlog", linthresh=1e-4)
    axes.set_title("6 beams, stop beta = %g" % stop)
    axes.legend()
    figure.tight_layout()
    pareto_png = os.path.join(arguments.out, "six_beams_pareto.png")
    figure.savefig(pareto_png, dpi=100)
    plt.close(figure)

    # The best layout's delta V^2 per baseline, split into its leaks; beside it the shortest layout
    # of the Pareto front, verified by the full 6-beam simulation (the best is often leak-free).
    best = result.ranking[0].evaluation
    shortest_front = pupilxt.evaluate(front[0].layout, [condition], sampling, curves=False,
                                      progress=arguments.progress)
    count = len(best.baselines)
    figure, panels = plt.subplots(1, 2, figsize=(max(10, 0.8 * count), 4), sharey=True)
    for axes, evaluation, what in ((panels[0], best, "best"), (panels[1], shortest_front, "shortest on the front")):
        draw_breakdown(axes, evaluation, what)
    panels[0].set_ylabel(r"$\Delta V^2$")
    figure.tight_layout()
    breakdown_png = os.path.join(arguments.out, "six_beams_best_breakdown.png")
    figure.savefig(breakdown_png, dpi=100)
    plt.close(figure)
    print("wrote", pareto_png, "and", breakdown_png)
    if arguments.check:
        for png in (pareto_png, breakdown_png):
            check_png(png)


if __name__ == "__main__":
    main()
