#!/usr/bin/env python3
"""Plots of a `pmcal experiment` report: reads REPORT_DIR/results.json and writes
PNG files beside it (each written to a temporary file, then renamed).

Usage: pmcal_report.py REPORT_DIR
"""
import json
import os
import sys
import tempfile

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

PAPER_RMS_GAP_MM = {"nominal": 0.53, "ikm": 0.46, "legs4": 0.33, "jacobian": 0.11}
LABELS = {"nominal": "a priori", "true": "true geometry"}


def label(name):
    return LABELS.get(name, name)


def save(fig, directory, name):
    fd, tmp = tempfile.mkstemp(prefix="." + name + ".", suffix=".png", dir=directory)
    os.close(fd)
    try:
        fig.savefig(tmp, dpi=110, bbox_inches="tight")
        os.replace(tmp, os.path.join(directory, name))
    finally:
        plt.close(fig)
        if os.path.exists(tmp):
            os.remove(tmp)


def entry(trial, name):
    return trial["methods"].get(name, {}) if name in trial["methods"] else trial.get(name, {})


def finite(values):
    return [v for v in values if v is not None and np.isfinite(v)]


def detail_trial(r):
    for t in r["trials"]:
        if t["measurement"] == "images":
            return t
    for t in r["trials"]:
        if any("gaps" in m for m in t["methods"].values()):
            return t
    return None


def level_trials(r, level):
    return [t for t in r["trials"] if t["level"] == level]


def plot_combination_errors(r, directory):
    combos = r["combinations"]
    methods = r["config"]["methods"]
    trials = level_trials(r, 0)
    scale = r["config"]["noise_scales"][0]
    if not combos or not trials:
        return
    first = detail_trial(r)
    fig, axes = plt.subplots(1, len(combos), figsize=(3.6 * len(combos), 4.2), squeeze=False)
    for k, c in enumerate(combos):
        ax = axes[0][k]
        data = []
        for m in methods:
            data.append(finite([1e3 * (entry(t, m)["combinations"][k] - c["true"])
                                for t in trials if "combinations" in entry(t, m)]))
        positions = np.arange(1, len(methods) + 1)
        ax.boxplot([d if d else [np.nan] for d in data], positions=positions, widths=0.5, showfliers=True)
        for i, m in enumerate(methods):
            crb = r["crb"].get(m)
            if isinstance(crb, list):
                b = 1e3 * crb[k] * scale
                ax.errorbar(positions[i] + 0.33, 0, yerr=[[b], [b]], fmt="none", ecolor="tab:green", capsize=4,
                            label="Cramer-Rao bound (1 sd)" if i == 0 else None)
            if first is not None and "combinations" in entry(first, m):
                ax.plot(positions[i], 1e3 * (entry(first, m)["combinations"][k] - c["true"]), "x", color="tab:red",
                        label="trial %d (%s)" % (first["trial"], first["measurement"]) if i == 0 else None)
        ax.axhline(0, color="grey", lw=0.8)
        ax.set_xticks(positions)
        ax.set_xticklabels([label(m) for m in methods], rotation=30)
        ax.set_title(c["text"])
        ax.set_ylabel("identified - true (mm)")
        if k == 0:
            ax.legend(fontsize=8, loc="best")
    fig.suptitle("Identified combination error over %d trials (noise x%g)" % (len(trials), scale))
    fig.tight_layout()
    save(fig, directory, "combination_errors.png")


def plot_gaps(r, directory):
    names = ["nominal"] + r["config"]["methods"] + ["true"]
    trials = level_trials(r, 0)
    if not trials:
        return
    fig, ax = plt.subplots(figsize=(1.3 * len(names) + 2, 4.2))
    data = [finite([1e3 * entry(t, n).get("gap_rms", np.nan) for t in trials]) for n in names]
    positions = np.arange(1, len(names) + 1)
    ax.boxplot([d if d else [np.nan] for d in data], positions=positions, widths=0.5)
    for i, n in enumerate(names):
        if n in PAPER_RMS_GAP_MM:
            ax.plot(positions[i] + 0.3, PAPER_RMS_GAP_MM[n], "D", color="tab:orange",
                    label="paper (real robot)" if n == "nominal" else None)
    first = detail_trial(r)
    if first is not None:
        for i, n in enumerate(names):
            v = entry(first, n).get("gap_rms")
            if v is not None:
                ax.plot(positions[i], 1e3 * v, "x", color="tab:red",
                        label="trial %d (%s)" % (first["trial"], first["measurement"]) if i == 0 else None)
    ax.set_yscale("log")
    ax.set_xticks(positions)
    ax.set_xticklabels([label(n) for n in names], rotation=30)
    ax.set_ylabel("RMS displacement gap, validation set (mm)")
    ax.set_title("Table II over %d trials" % len(trials))
    ax.legend(fontsize=8)
    save(fig, directory, "gaps.png")


def plot_gap_pairs(r, directory):
    t = detail_trial(r)
    if t is None:
        return
    names = ["nominal"] + r["config"]["methods"] + ["true"]
    fig, ax = plt.subplots(figsize=(1.3 * len(names) + 2, 4.2))
    for i, n in enumerate(names):
        g = entry(t, n).get("gaps")
        if g:
            x = np.full(len(g), i + 1.0) + np.linspace(-0.15, 0.15, len(g))
            ax.plot(x, 1e3 * np.array(g), "o", ms=3)
    ax.axhline(0, color="grey", lw=0.8)
    ax.set_yscale("symlog", linthresh=0.1)
    ax.set_xticks(np.arange(1, len(names) + 1))
    ax.set_xticklabels([label(n) for n in names], rotation=30)
    ax.set_ylabel("gap measured - predicted (mm)")
    ax.set_title("Displacement gaps of consecutive validation poses (trial %d)" % t["trial"])
    save(fig, directory, "gap_pairs.png")


def plot_residuals(r, directory):
    t = detail_trial(r)
    if t is None:
        return
    names = [n for n in ["nominal"] + r["config"]["methods"] if entry(t, n).get("prediction")]
    if not names:
        return
    cols = min(3, len(names))
    rows_n = (len(names) + cols - 1) // cols
    fig, axes = plt.subplots(rows_n, cols, figsize=(4.2 * cols, 3.4 * rows_n), squeeze=False)
    for ax in axes.flat[len(names):]:
        ax.set_visible(False)
    for ax, n in zip(axes.flat, names):
        rows = entry(t, n)["prediction"]
        X = np.array([row["X"][:2] for row in rows])
        e = np.array([1e3 * np.linalg.norm(row["error"]) for row in rows])
        s = ax.scatter(X[:, 0], X[:, 1], c=e, cmap="viridis", s=40)
        fig.colorbar(s, ax=ax, label="mm")
        ax.set_title("%s: RMS %.3f mm" % (label(n), np.sqrt(np.mean(e ** 2))))
        ax.set_xlabel("X (m)")
        ax.set_ylabel("Y (m)")
    fig.suptitle("Held-out board position error over the workspace (trial %d)" % t["trial"])
    fig.tight_layout()
    save(fig, directory, "residuals_workspace.png")


def plot_singular_values(r, directory):
    sv = r.get("singular_values_at_truth", {})
    if not sv:
        return
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for m, values in sv.items():
        v = np.array(values)
        ax.semilogy(np.arange(1, len(v) + 1), np.maximum(v, 1e-16), "o-", label=m)
    ax.set_xlabel("index")
    ax.set_ylabel("singular value (whitened)")
    ax.set_title("Identifiability at the truth (free parameters, nuisance projected out)")
    ax.legend(fontsize=8)
    save(fig, directory, "singular_values.png")


def plot_noise_sweep(r, directory):
    levels = r["summary"]["levels"]
    if len(levels) < 2:
        return
    names = ["nominal"] + r["config"]["methods"] + ["true"]
    scales = [lv["scale"] for lv in levels]
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for n in names:
        med = [1e3 * (lv["methods"][n]["gap_rms"].get("median") or np.nan) for lv in levels]
        lo = [1e3 * (lv["methods"][n]["gap_rms"].get("p25") or np.nan) for lv in levels]
        hi = [1e3 * (lv["methods"][n]["gap_rms"].get("p75") or np.nan) for lv in levels]
        a1.plot(scales, med, "o-", label=label(n))
        a1.fill_between(scales, lo, hi, alpha=0.15)
    a1.set_xscale("log")
    a1.set_yscale("log")
    a1.set_xlabel("noise scale (x base noise)")
    a1.set_ylabel("RMS gap, median and quartiles (mm)")
    a1.legend(fontsize=8)
    proposed = r["config"]["proposed"]
    for n in r["config"]["methods"]:
        if n == proposed:
            continue
        f = [lv["proposed_beats"][n]["fraction"] for lv in levels]
        a2.plot(scales, [np.nan if v is None else v for v in f], "o-", label="beats " + label(n))
    a2.axhline(0.5, color="grey", lw=0.8)
    a2.set_xscale("log")
    a2.set_ylim(0, 1)
    a2.set_xlabel("noise scale (x base noise)")
    a2.set_ylabel("fraction of trials, %s has the smaller RMS gap" % proposed)
    a2.legend(fontsize=8)
    save(fig, directory, "noise_sweep.png")


def main():
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    directory = sys.argv[1]
    with open(os.path.join(directory, "results.json")) as f:
        r = json.load(f)
    for plot in (plot_combination_errors, plot_gaps, plot_gap_pairs, plot_residuals, plot_singular_values,
                 plot_noise_sweep):
        plot(r, directory)


if __name__ == "__main__":
    main()
