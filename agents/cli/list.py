"""``smc-gym list``: tasks, scenarios and controllers; ``--ranges`` the sampled ranges of the
scenarios, ``--fields`` every env parameter with its unit, default and accepted values."""

from __future__ import annotations

import argparse

HELP = "list tasks, scenarios and controllers (and parameter ranges)"


def add_arguments(p: argparse.ArgumentParser) -> None:
    from smc_gym.tasks import TASK_SPECS

    p.add_argument("--task", choices=[*TASK_SPECS], help="only this task")
    p.add_argument("--ranges", action="store_true", help="also print the sampled-range tables")
    p.add_argument("--fields", action="store_true",
                   help="also print every env parameter (--set env.<field>=...) with its unit, "
                        "default and accepted values")


def field_rows(params_cls: type) -> list[dict[str, str]]:
    """One row per parameter field: name, unit, default, what it accepts, meaning."""
    import dataclasses

    from smc_gym.params_base import accepted

    rows = []
    for f in dataclasses.fields(params_cls):
        default = f.default
        rows.append({"field": f.name, "unit": f.metadata.get("unit", ""),
                     "default": f"{default:g}" if isinstance(default, float) else str(default),
                     "accepted": accepted(params_cls, f.name),
                     "meaning": f.metadata.get("doc", "")})
    return rows


def run(args: argparse.Namespace) -> None:
    from smc_gym.agents.cli._common import format_table
    from smc_gym.baselines import CONTROLLERS
    from smc_gym.scenarios import range_table
    from smc_gym.tasks import TASK_SPECS

    for name, spec in TASK_SPECS.items():
        if args.task and name != args.task:
            continue
        print(f"task {name}  (env {spec.env_id}, default scenario {spec.default_scenario})")
        print("  scenarios:")
        for sc in spec.scenarios:
            print(f"    {sc.name:18s} {sc.description}")
        print("  controllers:")
        for cname, c in CONTROLLERS[name].items():
            print(f"    {cname:18s} {c.description}")
        if args.ranges:
            sampled = [sc for sc in spec.scenarios if sc.ranges]
            print("  sampled ranges:")
            print("\n".join("    " + line for line in range_table(sampled).splitlines()))
        if args.fields:
            params_cls = type(next(iter(spec.scenarios)).defaults)
            print("  env fields (--set env.<field>=V or gym.make keyword):")
            table = format_table(field_rows(params_cls),
                                 ["field", "unit", "default", "accepted", "meaning"])
            print("\n".join("    " + line.rstrip() for line in table.splitlines()))
