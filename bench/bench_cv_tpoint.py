#!/usr/bin/python3
"""K-fold cross-validation of the fine calibration's choice of terms on real
TPOINT runs (issue 24): how well each way of choosing the model points at
stars it was not fitted to, the figure a user judges a calibration by.

For each run in ../shared/external/mmt-* (each README gives the source, the
conventions and the reference figure), the sightings are split into K folds
at random (fixed seed, the same folds for every method); each method is
fitted on K-1 folds and scored on the held-out one by the on-sky error
sqrt((dA cos E)^2 + dE^2); the figure is the RMS over all held-out sightings
in arcsec, leaving out the sightings a run's README calls outliers when
scoring (the fit must find them itself in each training set).

Methods: the default (`tcal fine`, terms auto, robust), a fixed term list
fitted by plain least squares without the masked sightings (the observer's
model, as the READMEs' references are computed), and any --terms lists.

Usage: PYTHONPATH=build/ci/python bench/bench_cv_tpoint.py [--folds 10] [--seed 1]
       [--shared ../shared/external] [--terms IE,CA,TF ...]
"""
import argparse
import math
import os
import sys

import numpy as np
import tcal

# The reference models of the READMEs: the mount terms tcal fits (TPOINT's
# IA, AN, AW are absorbed by the rotation T_i_t), the sightings masked.
RUNS = {
    "mmt-2020-07-08": ("bino_20200708.dat", "IE,NPAE,CA,TF,TX", [3, 4, 5], 1.014),
    "mmt-2020-09-29": ("hecto.dat", "IE,NPAE", [], 0.953),
}


def read_tpoint(path):
    """The A1 E1 A2 E2 lines of a TPOINT alt-az file (observed, raw)."""
    rows, header = [], 0
    for line in open(path):
        s = line.split("!")[0].strip()
        if not s or s.startswith(":"):
            continue
        if s.upper() == "END":
            break
        if header < 2:  # the caption, then the run parameters
            header += 1
            continue
        rows.append([float(x) for x in s.split()[:4]])
    return np.array(rows)


def sightings(rows, index):
    """tcal's sighting columns: a fixed telescope, INS attitude 0; TPOINT's
    azimuth is 180 deg - azimuth from north (README)."""
    r = rows[index]
    n = len(index)
    return {
        "id": [str(i + 1) for i in index],
        "ins_heading_deg": np.zeros(n), "ins_pitch_deg": np.zeros(n), "ins_roll_deg": np.zeros(n),
        "target_az_deg": np.mod(180.0 - r[:, 0], 360.0), "target_el_deg": r[:, 1],
        "encoder_az_deg": np.mod(180.0 - r[:, 2], 360.0), "encoder_el_deg": r[:, 3],
    }


def held_out_errors(rows, folds, fit):
    """On-sky error (arcsec) of each sighting when its fold is held out."""
    err = np.full(len(rows), np.nan)
    for k in range(folds.max() + 1):
        test = np.flatnonzero(folds == k)
        train = np.flatnonzero(folds != k)
        cal = fit(train)
        v = tcal.verify(cal, sightings(rows, test))
        de = np.asarray(v["error_el_deg"])
        da = np.asarray(v["error_az_deg"]) * np.cos(np.radians(rows[test, 1]))
        err[test] = np.hypot(da, de) * 3600.0
    return err


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--folds", type=int, default=10)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--shared", default=os.path.join(os.path.dirname(__file__), "..", "..",
                                                     "shared", "external"))
    ap.add_argument("--terms", nargs="*", default=[], help="more fixed term lists (robust fits)")
    a = ap.parse_args()
    print(f"{'run':16} {'method':34} {'held-out RMS arcsec':>20} {'/ expert':>9}")
    for run, (dat, expert, mask, reference) in RUNS.items():
        path = os.path.join(a.shared, run, dat)
        if not os.path.exists(path):
            print(f"{run}: {path} absent, skipped", file=sys.stderr)
            continue
        rows = read_tpoint(path)
        n = len(rows)
        folds = np.random.RandomState(a.seed).permutation(np.arange(n) % a.folds)
        scored = np.array([i + 1 not in mask for i in range(n)])
        masked = set(i - 1 for i in mask)

        def default(train):
            return tcal.fine(sightings(rows, train)).calibration

        def observer(train):
            keep = np.array([i for i in train if i not in masked])
            return tcal.fine(sightings(rows, keep), terms=expert, robust=False).calibration

        methods = [("default (terms auto, robust)", default),
                   (f"observer's {expert}, LS, masked", observer)]
        for t in a.terms:
            methods.append((f"{t}, robust", lambda tr, t=t: tcal.fine(sightings(rows, tr),
                                                                       terms=t).calibration))
        results = []
        for name, fit in methods:
            e = held_out_errors(rows, folds, fit)
            results.append((name, math.sqrt(np.mean(e[scored] ** 2))))
        ref = results[1][1]
        for name, rms in results:
            print(f"{run:16} {name:34} {rms:20.4f} {rms / ref:9.3f}")
        print(f"{run:16} {'(README reference for the observer)':34} {reference:20.4f}")


if __name__ == "__main__":
    main()
