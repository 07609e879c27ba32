"""Random search that re-tunes the bilateral SMC for one scenario (docs/tuning_bilateral.md).

    python -m scripts.tune_bilateral_smc [--scenario sponge] [--candidates 300] [--out tune.json]

The shipped preset ``smc`` was tuned for ``sponge`` and ``steel`` at once. A learned entry
trained on one scenario only competes with an SMC that also serves the other, so this script
gives the SMC the same chance: a seeded random search around the shipped preset, scored by the
mean episode cost on ``--scenario`` with the first 16 *tuning* seeds,
``smc_gym.agents.core.seeds.tuning_seeds`` (980 000 - 980 015; evaluation and validation seeds are
never used,
and ``--scenario heldout`` is refused). Any failed episode disqualifies a candidate. Prints the
best candidates and writes them with every score as JSON.
"""

from __future__ import annotations

import argparse
import dataclasses
import json

import numpy as np
from tqdm import tqdm

from smc_gym.agents.core.rollout import evaluate_batched
from smc_gym.agents.core.seeds import tuning_seeds
from smc_gym.baselines.bilateral import TUNED
from smc_gym.config import ConfigError
from smc_gym.scenarios import check_training_scenario
from smc_gym.tasks import TASK_SPECS

TUNE_SEEDS = tuning_seeds(16)
#: log-uniform factors around the shipped preset, per parameter
SPAN = {"C_x": 3.0, "D_x": 3.0, "lam_x": 2.0, "Q_m": 3.0, "D_F": 3.0, "lam_F": 2.0}
LAM_MAX = 1.0  # beyond the one-step gain of eq. 6 the discrete loop overshoots


def candidates(n: int, seed: int = 0) -> list[dict[str, float]]:
    """The shipped preset first, then ``n - 1`` seeded log-uniform perturbations of it."""
    rng = np.random.default_rng(seed)
    out = [{}]
    base = dataclasses.asdict(TUNED)
    for _ in range(n - 1):
        c = {k: float(base[k] * np.exp(rng.uniform(-np.log(f), np.log(f))))
             for k, f in SPAN.items()}
        c["lam_x"], c["lam_F"] = min(c["lam_x"], LAM_MAX), min(c["lam_F"], LAM_MAX)
        out.append(c)
    return out


def score(cand: dict[str, float], scenario: str) -> dict:
    rows = evaluate_batched("bilateral", "smc", scenario, TUNE_SEEDS, controller_overrides=cand)
    failed = any(m["failed"] for m in rows)
    cost = float(np.mean([m["cost"] for m in rows]))
    return {"cand": cand, "failed": failed, "cost": cost,
            "pos_nrmse": float(np.mean([m["pos_nrmse"] for m in rows])),
            "force_nrmse": float(np.mean([m["force_nrmse"] or 0.0 for m in rows]))}


def main(argv: list[str] | None = None) -> list[dict]:
    ap = argparse.ArgumentParser(prog="python -m scripts.tune_bilateral_smc", description=__doc__)
    ap.add_argument("--scenario", default="sponge")
    ap.add_argument("--candidates", type=int, default=300)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    try:
        check_training_scenario(TASK_SPECS["bilateral"].scenarios, args.scenario)
    except ConfigError as exc:
        ap.error(str(exc))
    if args.candidates < 1:
        ap.error(f"--candidates must be >= 1, got {args.candidates}")
    results = [score(c, args.scenario) for c in tqdm(candidates(args.candidates),
                                                       desc=f"tune on {args.scenario}")]
    ok = sorted((r for r in results if not r["failed"]), key=lambda r: r["cost"])
    print(f"{len(ok)}/{len(results)} admissible; shipped preset: {results[0]['cost']:.4g}")
    for r in ok[:5]:
        print(f"  cost {r['cost']:.4g} pos_nrmse {r['pos_nrmse']:.4g} force_nrmse "
              f"{r['force_nrmse']:.4g} {r['cand']}")
    if args.out:
        with open(args.out, "w") as fh:
            json.dump({"scenario": args.scenario, "seeds": list(TUNE_SEEDS), "results": results},
                      fh, indent=1)
    return ok


if __name__ == "__main__":
    main()
