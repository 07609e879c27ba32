"""The piezo task's hysteresis ablation: what the hysteresis costs each controller.

    python -m scripts.piezo_ablation [--episodes 32] [--free]

The geometric-mean cost of the reference SMC, the SMC behind the nominal inverse hysteresis and
the inverse-hysteresis PID on ``randomized`` (the first evaluation seeds: the tuned gains of all
three were chosen on the validation seeds, so those would score them in sample) with the
hysteresis off (width 0), as sampled (the nominal widths) and at twice the nominal widths
(``hyst_width`` 0.24, ``hyst_small`` 0.04). ``--free`` takes the load cell away, so only the
position tracking is scored. If the task tests hysteresis, a controller without a model of it
pays for it (the nominal column well above the width-0 one) and one with the inverse gets a
clear part of that back.
"""

from __future__ import annotations

import argparse

import numpy as np

from smc_gym.agents.core.rollout import rollout_batched
from smc_gym.agents.core.seeds import eval_seeds

#: the three hysteresis settings of the ablation: env overrides of ``randomized``
SETTINGS = {"width 0": {"hysteresis": False}, "nominal": {},
            "2x": {"hyst_width": 0.24, "hyst_small": 0.04}}
CONTROLLERS = ("smc", "smc-invhyst", "pi-pid")


def ablation(episodes: int = 32, free: bool = False) -> dict[str, dict[str, float]]:
    """``{controller: {setting: geometric-mean cost}}`` over the first ``episodes`` evaluation
    seeds."""
    seeds = list(eval_seeds(episodes))
    extra = {"load_cell": False} if free else {}
    out: dict[str, dict[str, float]] = {}
    for name in CONTROLLERS:
        out[name] = {}
        for setting, env in SETTINGS.items():
            costs = [t.metrics()["cost"] for t in rollout_batched(
                "piezo", name, "randomized", seeds, {**env, **extra})]
            out[name][setting] = float(np.exp(np.mean(np.log(np.maximum(costs, 1e-6)))))
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=32)
    ap.add_argument("--free", action="store_true", help="no load cell: position tracking only")
    args = ap.parse_args(argv)
    table = ablation(args.episodes, args.free)
    print("| controller | " + " | ".join(SETTINGS) + " | nominal / width 0 |")
    print("|---|" + "---|" * (len(SETTINGS) + 1))
    for name, row in table.items():
        print(f"| `{name}` | " + " | ".join(f"{row[s]:.3f}" for s in SETTINGS)
              + f" | {row['nominal'] / row['width 0']:.2f} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
