"""Grid search that produced the tuned ``smc`` preset of the contact task (docs/tuning.md).

    python -m scripts.tune_contact_smc [--quick] [--scenario randomized] [--out tune.json]

Each candidate runs on the deterministic force-limit scenarios (``paper-limit40``,
``paper-limit12``, ``nominal-limit12``) and on the training distribution ``--scenario``
(``randomized``; ``randomized-delay`` re-tunes for measurement delay) with the first 16 *tuning*
seeds, ``smc_gym.agents.core.seeds.tuning_seeds`` (980 000 - 980 015; evaluation and validation
seeds are never
used here, and ``--scenario heldout`` is refused). A candidate is admissible
if no episode fails, its out-of-contact tracking RMSE is <= 1 mm and its force-limit exceedance
RMS is <= 1 N on every deterministic scenario (half the README target, as margin). Admissible
candidates are ranked by their mean episode cost on that distribution (tracking, force error
and control activity, ``smc_gym.metrics.contact_metrics``).
"""

from __future__ import annotations

import argparse
import itertools
import json
from multiprocessing import Pool

import numpy as np
from tqdm import tqdm

from smc_gym.agents.core.rollout import evaluate_batched, run_episode
from smc_gym.agents.core.seeds import tuning_seeds
from smc_gym.config import ConfigError
from smc_gym.scenarios import check_training_scenario
from smc_gym.tasks import TASK_SPECS

TUNE_SEEDS = tuning_seeds(16)
DETERMINISTIC = ("paper-limit40", "paper-limit12", "nominal-limit12")


def score(job: tuple[dict, str]) -> dict:
    cand, scenario = job
    det = [run_episode("contact", "smc", sc, TUNE_SEEDS[0], controller_overrides=cand).metrics()
           for sc in DETERMINISTIC]
    rnd = evaluate_batched("contact", "smc", scenario, TUNE_SEEDS, controller_overrides=cand)
    return {"cand": cand,
            "det_track": [m["track_rmse"] for m in det],
            "det_force": [m["force_exceed_rms"] for m in det],
            "failed": int(sum(m["failed"] for m in det + rnd)),
            "rand_cost_mean": float(np.mean([m["cost"] for m in rnd])),
            "rand_cost_median": float(np.median([m["cost"] for m in rnd])),
            "rand_track_median": float(np.median([m["track_rmse"] for m in rnd
                                                  if m["track_rmse"] is not None]))}


def admissible(r: dict) -> bool:
    return r["failed"] == 0 and max(r["det_track"]) <= 1e-3 and max(r["det_force"]) <= 1.0


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="a small grid")
    ap.add_argument("--gains", action="store_true",
                    help="the position-loop gains only (C, lam down to 0.1, D), force loop as "
                         "tuned: the grid used to re-tune for measurement delay")
    ap.add_argument("--scenario", default="randomized",
                    help="training distribution to rank on (randomized, randomized-delay)")
    ap.add_argument("--out", default="tune_contact_smc.json")
    args = ap.parse_args()
    try:
        check_training_scenario(TASK_SPECS["contact"].scenarios, args.scenario)
    except ConfigError as exc:
        ap.error(str(exc))
    grid = {"C": [150.0], "lam": [0.3], "D": [300.0], "eta_F": [0.2, 0.5],
            "D_F": [1000.0], "sigma_cap": [0.0, 0.5]} if args.quick else {
        "C": [50.0, 100.0, 150.0, 250.0], "lam": [0.05, 0.1, 0.2, 0.3], "D": [30.0, 100.0, 300.0],
        "eta_F": [0.2], "D_F": [3000.0], "sigma_cap": [0.0]} if args.gains else {
        "C": [100.0, 150.0, 250.0], "lam": [0.2, 0.3, 0.5], "D": [100.0, 300.0, 1000.0],
        "eta_F": [0.2, 0.5, 1.0], "D_F": [300.0, 1000.0, 3000.0], "sigma_cap": [0.0, 0.5]}
    fixed = {"eta": 0.0, "contact_threshold": 2.0}
    cands = [dict(zip(grid, v), **fixed) for v in itertools.product(*grid.values())]
    with Pool(2) as pool:
        jobs = [(c, args.scenario) for c in cands]
        results = list(tqdm(pool.imap(score, jobs), total=len(cands), desc="tuning"))
    ok = sorted(filter(admissible, results), key=lambda r: r["rand_cost_mean"])
    print(f"{len(ok)} of {len(results)} candidates admissible; best 10:")
    for r in ok[:10]:
        print(json.dumps(r))
    with open(args.out, "w") as fh:
        json.dump({"scenario": args.scenario, "seeds": list(TUNE_SEEDS), "grid": grid,
                   "fixed": fixed, "results": results}, fh, indent=1)


if __name__ == "__main__":
    main()
