"""Grid search that produced the tuned ``smc`` preset of the contact task (docs/tuning.md).

    python -m benchmarks.tune_contact_smc [--quick]

Scores each candidate on the deterministic paper force-limit scenarios and on ``randomized``
with *training* seeds (0-7; evaluation seeds are never used here). The objective is the worst
force-limit exceedance RMS over the scenarios, among candidates whose out-of-contact tracking
RMSE is below 1 mm everywhere and that never fail; ties broken by mean cost.
"""

from __future__ import annotations

import argparse
import itertools
import json
from multiprocessing import Pool

import numpy as np
from tqdm import tqdm

from agents.rollout import run_episode

TUNE_SEEDS = tuple(range(8))
DETERMINISTIC = ("paper-limit12", "paper-limit40", "nominal-limit12")


def score(cand: dict) -> dict:
    rows = []
    for sc in DETERMINISTIC:
        rows.append(run_episode("contact", "smc", sc, 0, controller_overrides=cand).metrics())
    for seed in TUNE_SEEDS:
        rows.append(run_episode("contact", "smc", "randomized", seed,
                                controller_overrides=cand).metrics())
    fexc = [r["force_exceed_rms"] for r in rows if r["force_exceed_rms"] is not None]
    return {"cand": cand, "worst_force": float(max(fexc)),
            "worst_det_force": float(max(r["force_exceed_rms"] for r in rows[:3])),
            "worst_track": float(max(r["track_rmse"] for r in rows)),
            "failed": int(sum(r["failed"] for r in rows)),
            "mean_cost": float(np.mean([r["cost"] for r in rows]))}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a small grid")
    ap.add_argument("--out", default="tune_contact_smc.json")
    args = ap.parse_args()
    grid = {"C": [150.0, 300.0], "lam": [0.4], "D": [300.0], "eta_F": [0.2, 0.5],
            "D_F": [1000.0], "sigma_cap": [0.0, 0.5]} if args.quick else {
        "C": [100.0, 150.0, 250.0, 400.0], "lam": [0.3, 0.5, 0.7], "D": [100.0, 300.0, 1000.0],
        "eta_F": [0.2, 0.5, 1.0], "D_F": [300.0, 1000.0, 3000.0], "sigma_cap": [0.0, 0.5]}
    cands = [dict(zip(grid, v), eta=0.0) for v in itertools.product(*grid.values())]
    with Pool(2) as pool:
        results = list(tqdm(pool.imap(score, cands), total=len(cands), desc="tuning"))
    ok = [r for r in results if r["failed"] == 0 and r["worst_track"] <= 1e-3]
    ok.sort(key=lambda r: (r["worst_force"], r["mean_cost"]))
    for r in ok[:10]:
        print(json.dumps(r))
    with open(args.out, "w") as fh:
        json.dump({"grid": grid, "results": results}, fh, indent=1)


if __name__ == "__main__":
    main()
