"""The ``smc-gym`` command line: one module per verb.

    smc-gym list [--task T] [--ranges] [--fields]
    smc-gym simulate --task contact --controller smc --scenario paper-limit12 --seed 0 \\
        --out run.npz --plot run.png [--json] [--set env.<field>=V] [--set controller.<field>=V]
    smc-gym demo [--out-dir demo]
    smc-gym train configs/train/contact_ppo.yaml [--seed 1] [--set algo.learning_rate=3e-4]
    smc-gym train --resume runs/contact_ppo/1
    smc-gym tune configs/tune/contact_smc_delay.yaml [--jobs 2] [--set budget.cpu_seconds=600]
    smc-gym evaluate runs/contact_ppo/1 --scenario heldout --episodes 100 [--json]
    smc-gym benchmark configs/benchmark/quick.yaml [--jobs 2] [--executor ray]

A verb is a module of this package named in :data:`VERBS` that defines ``HELP`` (one line),
``add_arguments(parser)`` and ``run(args) -> int | None``; it imports what its work needs
inside ``run``, so building the parser stays cheap and ``list``, ``simulate`` and ``demo``
never import torch.

Exit codes: 0 success; 2 a usage error (bad argument, key, value or path, or a verb whose
optional dependency is not installed: the message names the extra), reported as one line
``smc-gym: error: ...`` on stderr; 1 anything else: a failed run (``demo`` missing its
targets), a file system failure, or an unexpected exception, which is a bug and is reported
with its traceback. Output files are written all-or-nothing after the work succeeded, so a
failed command leaves existing files untouched.
"""

from __future__ import annotations

import importlib
import shlex
import sys
import traceback

import numpy as np

from smc_gym.agents.cli._common import (
    EXIT_FAILURE,
    EXIT_USAGE,
    ConfigError,
    Parser,
    UsageError,
    missing_extra,
)

#: The verbs, in the order ``--help`` lists them; each is the module ``smc_gym.agents.cli.<verb>``.
VERBS = ("list", "simulate", "demo", "train", "tune", "evaluate", "benchmark")


def build_parser() -> Parser:
    import smc_gym

    ap = Parser(prog="smc-gym", description="Learned controllers vs sliding-mode control.")
    ap.add_argument("--version", action="version", version=f"smc-gym {smc_gym.__version__}")
    sub = ap.add_subparsers(dest="verb", metavar="VERB", required=True, parser_class=Parser)
    for verb in VERBS:
        module = importlib.import_module(f"smc_gym.agents.cli.{verb}")
        p = sub.add_parser(verb, help=module.HELP, description=module.HELP)
        module.add_arguments(p)
        p.set_defaults(run=module.run)
    return ap


def main(argv: list[str] | None = None) -> int:
    """Run ``smc-gym`` with ``argv`` (default ``sys.argv[1:]``); returns the exit code."""
    # [*argv], not list(argv): in this package's namespace ``list`` is the verb module
    argv = sys.argv[1:] if argv is None else [*argv]
    try:
        args = build_parser().parse_args(argv)
    except SystemExit as exc:  # argparse: --help, --version or a usage error already printed
        return exc.code if isinstance(exc.code, int) else EXIT_USAGE
    args.command = shlex.join(["smc-gym", *argv])
    try:
        # Overflow in a controller is caught where it matters (a non-finite action raises a
        # ValueError naming it), so NumPy's warnings would only add lines to the error.
        with np.errstate(all="ignore"):
            code = args.run(args)
    except (UsageError, ConfigError) as exc:
        print(f"smc-gym: error: {one_line(exc)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print("smc-gym: interrupted", file=sys.stderr)
        return 130
    except OSError as exc:  # the file system failed us (disk full, ...): not a usage error
        where = f"{exc.filename}: " if exc.filename else ""
        print(f"smc-gym: error: {where}{exc.strerror or one_line(exc)}", file=sys.stderr)
        return EXIT_FAILURE
    except Exception as exc:
        message = (missing_extra(exc, f"the {args.verb} command")
                   if isinstance(exc, ModuleNotFoundError) else None)
        if message is not None:  # an optional dependency, not a bug
            print(f"smc-gym: error: {message}", file=sys.stderr)
            return EXIT_USAGE
        traceback.print_exc()
        print(f"smc-gym: internal error: {type(exc).__name__}: {one_line(exc)}\n"
              f"This is a bug in smc-gym; please report it with the command "
              f"({args.command}) and the traceback above.", file=sys.stderr)
        return EXIT_FAILURE
    return int(code or 0)


def one_line(exc: BaseException) -> str:
    lines = str(exc).strip().splitlines()
    return lines[0] if lines else type(exc).__name__


__all__ = ["VERBS", "build_parser", "main"]
