#!/usr/bin/python3
"""Compares what `pmcal observe` measured in a dataset with the renderer's ground truth.

    compare_observations.py DATASET TRUTH.csv [--json] [--min-visible F]

DATASET holds board_poses.csv and leg_lines.csv (docs/dataset.md); TRUTH.csv is the
truth.csv of `pmcal render` (docs/rendering.md), whose image names are those of the
dataset's joints.csv. Prints: boards measured, position and angle errors, chi-square per
degree of freedom against the reported covariances; rods measured of the visible ones
(visible_fraction >= F, default 0.3), direction error RMS/median/max, chi-square of the
lines (4 dof with a moment, 2 without).
"""
import argparse
import csv
import json
import math
import os
import sys

import numpy as np


def rows(path):
    with open(path) as f:
        lines = [l for l in f if l.strip() and not l.startswith("#")]
    return list(csv.DictReader(lines))


def num(row, key):
    v = row.get(key, "")
    return float(v) if v not in ("", None) else None


def rotation(rv):
    """Rotation matrix of a rotation vector (Rodrigues)."""
    rv = np.asarray(rv, float)
    a = np.linalg.norm(rv)
    if a < 1e-15:
        return np.eye(3)
    k = rv / a
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + math.sin(a) * K + (1 - math.cos(a)) * K @ K


def log_rotation(R):
    """Rotation vector of a rotation matrix."""
    c = max(-1.0, min(1.0, (np.trace(R) - 1) / 2))
    a = math.acos(c)
    w = np.array([R[2, 1] - R[1, 2], R[0, 2] - R[2, 0], R[1, 0] - R[0, 1]])
    return w * (0.5 if a < 1e-9 else a / (2 * math.sin(a)))


def covariance(row, names, sd_default):
    """The 6 x 6 covariance of a row's upper-triangle cov_* columns, else diagonal sds."""
    first = f"cov_{names[0]}_{names[0]}"
    if row.get(first, "") not in ("", None):
        C = np.zeros((6, 6))
        for i in range(6):
            for j in range(i, 6):
                C[i, j] = C[j, i] = float(row[f"cov_{names[i]}_{names[j]}"])
        return C
    return np.diag(np.square(sd_default(row)))


def stats(values):
    v = np.asarray(values, float)
    if v.size == 0:
        return {"n": 0}
    return {"n": int(v.size), "rms": float(np.sqrt(np.mean(v**2))), "median": float(np.median(v)),
            "max": float(np.max(v)), "mean": float(np.mean(v))}


def compare(dataset, truth_csv, min_visible):
    truth = rows(truth_csv)
    boards_true = {r["image"]: r for r in truth if r["object"] == "board"}
    rods_true = {(r["image"], int(r["rod"])): r for r in truth if r["object"] == "rod"}
    path = lambda name: os.path.join(dataset, name)
    boards = rows(path("board_poses.csv")) if os.path.exists(path("board_poses.csv")) else []
    lines = rows(path("leg_lines.csv")) if os.path.exists(path("leg_lines.csv")) else []

    pos_mm, ang_mrad, chi_board, beyond3 = [], [], [], 0
    for b in boards:
        t = boards_true.get(b["image"])
        if t is None:
            continue
        R_obs = rotation([num(b, k) for k in ("rx", "ry", "rz")])
        R_true = rotation([num(t, k) for k in ("rx", "ry", "rz")])
        dp = np.array([num(b, k) - num(t, k) for k in ("tx", "ty", "tz")])
        dw = log_rotation(R_obs @ R_true.T)
        pos_mm.append(1e3 * np.linalg.norm(dp))
        ang_mrad.append(1e3 * np.linalg.norm(dw))
        C = covariance(b, ["tx", "ty", "tz", "rx", "ry", "rz"],
                       lambda r: [num(r, f"sd_{k}") or 1e-3 for k in ("tx", "ty", "tz", "rx", "ry", "rz")])
        e = np.concatenate([dp, dw])
        chi_board.append(float(e @ np.linalg.solve(C, e)) / 6)
        beyond3 += int(np.sum(np.abs(e) > 3 * np.sqrt(np.diag(C))))

    visible = {k for k, r in rods_true.items() if float(r["visible_fraction"]) >= min_visible}
    dir_mrad, chi_line, measured_visible, measured = [], [], 0, 0
    for l in lines:
        key = (l["image"], int(l["rod"]))
        t = rods_true.get(key)
        if t is None:
            continue
        measured += 1
        measured_visible += key in visible
        u = np.array([num(l, k) for k in ("ux", "uy", "uz")])
        u /= np.linalg.norm(u)
        ut = np.array([num(t, k) for k in ("ux", "uy", "uz")])
        dir_mrad.append(1e3 * math.acos(max(-1.0, min(1.0, abs(float(u @ ut))))))
        has_m = l.get("mx", "") not in ("", None)
        if l.get("cov_ux_ux", "") not in ("", None):
            C = covariance(l, ["ux", "uy", "uz", "mx", "my", "mz"], None)
            mt = np.array([num(t, k) for k in ("mx", "my", "mz")])
            e = np.concatenate([u - ut, (np.array([num(l, k) for k in ("mx", "my", "mz")]) - mt)
                                if has_m else np.zeros(3)])
            if not has_m:
                C, e = C[:3, :3], e[:3]
            dof = 4 if has_m else 2
            chi_line.append(float(e @ np.linalg.pinv(C, rcond=1e-12, hermitian=True) @ e) / dof)

    return {
        "images": len(boards_true),
        "boards_measured": len(boards),
        "board_position_mm": stats(pos_mm),
        "board_angle_mrad": stats(ang_mrad),
        "board_chi2_per_dof": stats(chi_board),
        "board_components_beyond_3sd": beyond3,
        "rods_visible": len(visible),
        "rods_measured": measured,
        "rods_measured_of_visible": measured_visible,
        "rod_direction_mrad": stats(dir_mrad),
        "line_chi2_per_dof": stats(chi_line),
    }


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("dataset")
    p.add_argument("truth")
    p.add_argument("--json", action="store_true")
    p.add_argument("--min-visible", type=float, default=0.3)
    a = p.parse_args()
    r = compare(a.dataset, a.truth, a.min_visible)
    if a.json:
        json.dump(r, sys.stdout, indent=1)
        print()
        return
    f = lambda s, unit: (f"{s['rms']:.3g} {unit} RMS (median {s['median']:.3g}, max {s['max']:.3g})"
                         if s["n"] else "none")
    print(f"boards: {r['boards_measured']} of {r['images']} measured; position {f(r['board_position_mm'], 'mm')}; "
          f"angle {f(r['board_angle_mrad'], 'mrad')}")
    cb = r["board_chi2_per_dof"]
    if cb["n"]:
        print(f"  chi-square/6: mean {cb['mean']:.3g}, median {cb['median']:.3g}; "
              f"{r['board_components_beyond_3sd']} of {6 * cb['n']} components beyond 3 sd")
    print(f"rods: {r['rods_measured_of_visible']} of {r['rods_visible']} visible measured "
          f"({r['rods_measured']} in all); direction {f(r['rod_direction_mrad'], 'mrad')}")
    cl = r["line_chi2_per_dof"]
    if cl["n"]:
        print(f"  lines chi-square/dof: mean {cl['mean']:.3g}, median {cl['median']:.3g} over {cl['n']}")


if __name__ == "__main__":
    main()
