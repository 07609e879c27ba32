"""The budget axis: both sides tuned at each of several CPU budgets, then scored alike.

A benchmark config with a ``budgets`` block::

    budgets:
      cpu_minutes: [10, 30, 100]      # the budgets, per side
      seeds: [1, 2, 3, 4, 5]          # training seeds of each budget's chosen learner config
      rival: smc                      # the side(s) every learner meets at its own budget
      sides:
        - {label: smc, tune: ../tune/budget/contact_delay_smc.yaml}
        - {label: scheduled, tune: ../tune/budget/contact_delay_scheduled.yaml}

runs one ``smc-gym tune`` study per side (:mod:`smc_gym.agents.learning.tune`), one trial at a
time, up to the largest budget, in ``<runs-dir>/studies/<benchmark>/<side>/``. A study draws
each trial from the trials before it only, so its first trials are exactly a study of a
smaller budget: the choice at budget B is the best complete trial among the trials that fit in
B, the trial during which B runs out ending as a study of budget B would end it
(:func:`smc_gym.agents.learning.tune.within_budget`). At each budget:

- a controller side (``controller: smc``) becomes a baseline entry with the chosen gains,
  labelled ``<side>@<B>min``;
- a learner side becomes a train entry: the chosen trial's config (its trial length
  included), trained again on ``seeds``, the benchmark's training seeds, so the score is that
  of the config and not of the trial's own lucky seed;
- every learner entry meets the rival side tuned with the same budget head to head (``rival``
  may list up to four controller sides: each learner meets each of them at its budget, and
  each gets its own smallest-budget table and row of the plot, in the order listed).

What a budget counts (docs/budgets.md): the CPU-seconds of the study's trials, each measured
by ``time.process_time`` in the process that ran it, validation included: what it cost to
produce the controller a user would deploy (the chosen trial is one of them). The re-training
on ``seeds`` measures that choice; its CPU is recorded beside the budget, not charged to it.
Each study records the machine's load over every session that added trials
(``sessions.json``), since CPU-seconds compare only on one machine under one load: the report
shows the highest 1-minute load behind each budget.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from smc_gym.agents.core.seeds import MAX_BENCHMARK_TRAIN_SEED
from smc_gym.agents.core.stats import Comparison
from smc_gym.config import ConfigError

SCHEMA: dict[str, Any] = {
    "type": "object", "additionalProperties": False, "required": ["cpu_minutes", "sides", "rival"],
    "properties": {
        "cpu_minutes": {"type": "array", "minItems": 1, "maxItems": 8, "uniqueItems": True,
                        "items": {"type": "number", "exclusiveMinimum": 0, "maximum": 6000}},
        "seeds": {"type": "array", "minItems": 1, "maxItems": 20, "uniqueItems": True,
                  "items": {"type": "integer", "minimum": 0,
                            "maximum": MAX_BENCHMARK_TRAIN_SEED}},
        # a side's label or a list of them: checked in resolve, where the labels are known
        "rival": {"type": ["string", "array"], "items": {"type": "string"}},
        "sides": {"type": "array", "minItems": 2, "maxItems": 12, "items": {
            "type": "object", "additionalProperties": False, "required": ["label", "tune"],
            "properties": {
                "label": {"type": "string", "pattern": r"^[A-Za-z0-9][A-Za-z0-9_.+-]{0,40}$"},
                "tune": {"type": "string", "minLength": 1}}}},
    },
}
DEFAULT_SEEDS = (1, 2, 3, 4, 5)
#: rival sides a budget axis may name: each adds a head-to-head test per learner, budget and
#: suite to the report's one Holm family
MAX_RIVALS = 4


def level_label(side: str, minutes: float) -> str:
    return f"{side}@{minutes:g}min"


def resolve(raw: Mapping[str, Any], name: str, base: Path, runs_dir: Path) -> dict[str, Any]:
    """The checked ``budgets`` block: each side's tune config loaded, its study folder named."""
    import optuna  # noqa: F401  (the studies run on it: missing, the CLI names the tune extra)

    from smc_gym.agents.learning import tune

    levels = sorted(float(m) for m in raw["cpu_minutes"])
    sides, labels = [], [s["label"] for s in raw["sides"]]
    if len(set(labels)) != len(labels):
        raise ConfigError("budgets.sides: two sides have the same label")
    rivals = [raw["rival"]] if isinstance(raw["rival"], str) else list(raw["rival"])
    if not 1 <= len(rivals) <= MAX_RIVALS:
        raise ConfigError(f"budgets.rival: give one side's label or a list of 1 to "
                          f"{MAX_RIVALS} controller sides' labels, got {len(rivals)}")
    for r in rivals:
        if rivals.count(r) > 1:
            raise ConfigError(f"budgets.rival: {r!r} is listed twice")
        if r not in labels:
            raise ConfigError(f"budgets.rival: {r!r} is not a side; accepted: "
                              f"{', '.join(labels)}")
    for i, s in enumerate(raw["sides"]):
        path = Path(s["tune"])
        path = path if path.is_absolute() or path.is_file() else base / path
        try:
            tcfg = tune.load(path)
        except ConfigError as exc:
            raise ConfigError(f"budgets.sides[{i}]: {exc}") from None
        kind = "controller" if "controller" in tcfg else "learner"
        sides.append({"label": s["label"], "tune": str(path), "kind": kind,
                      "task": tcfg["task"], "scenario": tcfg["scenario"],
                      "study": str(runs_dir / "studies" / name / s["label"])})
    tasks = {s["task"] for s in sides}
    if len(tasks) != 1:
        raise ConfigError(f"budgets.sides: every side tunes one task, got {sorted(tasks)}")
    for r in rivals:
        if next(s for s in sides if s["label"] == r)["kind"] != "controller":
            raise ConfigError(f"budgets.rival: {r!r} tunes a train config; a rival is a "
                              f"controller's study (controller: ...)")
    if not any(s["kind"] == "learner" for s in sides):
        raise ConfigError("budgets.sides: no side tunes a train config; nothing learns")
    return {"cpu_minutes": levels, "seeds": list(raw.get("seeds", DEFAULT_SEEDS)),
            "rivals": rivals, "sides": sides,
            # where the chosen configs' entries resolve, once the studies have run
            "base": str(base), "runs_dir": str(runs_dir)}


def study_cells(cfg: Mapping[str, Any], keep_runs: bool = False, progress: bool = False
                ) -> list[dict[str, Any]]:
    """One cell per side: its study run (or resumed) up to the largest budget; ``progress``:
    each study shows its own bar of CPU-seconds spent (when the studies run one at a time in
    this process)."""
    b = cfg.get("budgets")
    if not b:
        return []
    top = 60.0 * max(b["cpu_minutes"])
    return [{"kind": "study", "tune": s["tune"], "out_dir": s["study"], "cpu_seconds": top,
             "task": s["task"], "side_kind": s["kind"], "progress": progress,
             **({"keep_runs": True} if keep_runs else {})}
            for s in b["sides"]]


def _study_code(cell: Mapping[str, Any]) -> str:
    """The digest of what a study's trials run: the task's code, and the learning code for a
    learner's (:mod:`smc_gym.agents.core.provenance`)."""
    if cell["side_kind"] == "learner":
        from smc_gym.agents.learning.policy import learning_code_version

        return learning_code_version(cell["task"])
    from smc_gym.agents.core.rollout import code_version

    return code_version(cell["task"])


def run_study(cell: Mapping[str, Any]) -> dict[str, Any]:
    """Run one side's study until it has spent ``cpu_seconds`` (resuming its journal), and
    return its trials. A study that other code started is refused unless ``keep_runs``: its
    trials would mix two codes."""
    from smc_gym.agents.learning import tune

    out_dir = Path(cell["out_dir"])
    out_dir.mkdir(parents=True, exist_ok=True)
    code, stamp = _study_code(cell), out_dir / "code.json"
    if stamp.is_file():
        old = json.loads(stamp.read_text()).get("code")
        if old != code and not cell.get("keep_runs"):
            raise ConfigError(f"study {str(out_dir)!r} was started by other code (code {old}, "
                              f"today {code}); move it away to start again, or pass "
                              f"--keep-runs to resume it")
    else:
        stamp.write_text(json.dumps({"code": code}) + "\n")
    tcfg = tune.load(cell["tune"], [f"budget.cpu_seconds={cell['cpu_seconds']}"])
    log = SessionLog(out_dir / "sessions.json")
    try:
        # the session's record begins once this process holds the study
        result = tune.run(tcfg, out_dir, progress=bool(cell.get("progress")),
                          command=f"smc-gym benchmark (study {cell['tune']})",
                          callbacks=[log.after_trial],
                          on_start=lambda: log.start(tune.read_trials(out_dir) or []))
    finally:
        sessions = log.close()
    # what within_budget and the plots read of a trial
    keep = ("number", "state", "value", "params", "cpu_seconds", "env_steps",
            "stopped_by_budget", "last_validation_cpu", "interrupted", "rerun_of")
    return {"trials": [{k: t[k] for k in keep if k in t} for t in result["trials"]],
            "spent": result["spent"], "name": tcfg["name"], "sessions": sessions}


class SessionLog:
    """The machine's load over each session that adds trials to a study (CPU-seconds of a
    loaded machine are not those of an idle one: the report shows the worst behind each
    budget), in ``sessions.json``: one record a session, ``trials_before``/``trials_after``
    counted in :func:`tune.charged` trials as :func:`tune.within_budget` counts them, the
    1-minute load at its start, at its last update and the highest seen after any trial. The
    record is written when the session starts (:meth:`start`, once this process holds the
    study) and again after a trial at most once a minute, so a session a stop kills keeps it;
    its trials are then up to the next session's ``trials_before`` (:func:`session_trials`)."""

    #: wall-seconds between two writes of the record during a session
    EVERY = 60.0

    def __init__(self, path: Path) -> None:
        self.path, self.sessions, self.rec = path, [], None

    def start(self, trials: Sequence[Mapping[str, Any]]) -> None:
        """Begin this session's record: ``trials`` the study's trials before it."""
        from smc_gym.agents.learning import tune

        self.sessions = json.loads(self.path.read_text()) if self.path.is_file() else []
        n = tune.paid(trials)[1]
        load = list(os.getloadavg())
        self.rec = {"trials_before": n, "trials_after": n, "load_before": load,
                    "load_after": load, "max_load": load[0]}
        self.sessions.append(self.rec)
        self._write()

    def after_trial(self, _study: Any, trial: Any) -> None:
        from smc_gym.agents.learning import tune

        if self.rec is None:
            return
        if tune.charged(trial.state.name, trial.user_attrs):
            self.rec["trials_after"] += 1
        load = list(os.getloadavg())
        self.rec["load_after"], self.rec["max_load"] = load, max(self.rec["max_load"], load[0])
        if time.monotonic() - self.written >= self.EVERY:
            self._write()

    def close(self) -> list[dict[str, Any]]:
        """The sessions, this one dropped if it added no trial (nothing written if it never
        started: another process held the study)."""
        if self.rec is None:
            return json.loads(self.path.read_text()) if self.path.is_file() else []
        if self.rec["trials_after"] == self.rec["trials_before"]:
            self.sessions.remove(self.rec)
        self._write()
        self.rec = None
        return self.sessions

    def _write(self) -> None:
        from smc_gym.agents.core.io import atomic_write_text

        atomic_write_text(self.path, json.dumps(self.sessions, indent=1) + "\n")
        self.written = time.monotonic()


def session_trials(sessions: Sequence[Mapping[str, Any]]) -> list[tuple[int, int]]:
    """Each session's trials as ``(first, end)`` in paid trials: from its ``trials_before`` to
    the next session's (a session a stop killed wrote its last count up to a minute early), the
    last one to its own ``trials_after``."""
    return [(x["trials_before"], sessions[i + 1]["trials_before"] if i + 1 < len(sessions)
             else x["trials_after"]) for i, x in enumerate(sessions)]


def max_load(session: Mapping[str, Any]) -> float:
    """The highest 1-minute load a session record saw (records before ``max_load`` hold only
    the loads at the start and end of their session)."""
    return max(session["load_before"][0], session["load_after"][0],
               session.get("max_load", 0.0))


def expand(cfg: Mapping[str, Any], studies: Mapping[str, Mapping[str, Any]],
           resolve_entry: Callable[..., Any]) -> dict[str, Any]:
    """``cfg`` with an entry per side and budget, the head-to-head pairs of each learner with
    the rival at its budget, and ``budget_levels``: per side and budget, what was spent and
    chosen. ``studies`` holds each side's :func:`run_study` output by label (a side whose
    study failed has none: its levels say so); ``resolve_entry(raw, i, base, runs_dir)``
    resolves a raw entry (:func:`smc_gym.agents.benchmark.config.resolve`'s own)."""
    from smc_gym.agents.learning import tune

    b = cfg["budgets"]
    base, runs_dir = Path(b["base"]), Path(b["runs_dir"])
    entries, pairs, levels = list(cfg["entries"]), [], []
    for side in b["sides"]:
        study = studies.get(side["label"])
        tcfg = tune.load(side["tune"])
        for minutes in b["cpu_minutes"]:
            label = level_label(side["label"], minutes)
            rec: dict[str, Any] = {"side": side["label"], "kind": side["kind"],
                                   "cpu_minutes": minutes, "entry": None}
            if study is None:
                levels.append({**rec, "why": "its study failed"})
                continue
            w = tune.within_budget(study["trials"], 60.0 * minutes,
                                   finish_last=side["kind"] == "controller")
            # the sessions whose trials this budget took
            sessions = study.get("sessions", [])
            used = [x for x, (first, end) in zip(sessions, session_trials(sessions), strict=True)
                    if first < w["trials"] and end > first]
            rec.update(spent_cpu_seconds=w["cpu_seconds"], trials=w["trials"],
                       max_load=max((max_load(x) for x in used), default=None))
            best = w["best"]
            if best is None:
                levels.append({**rec, "why": f"no trial finished within {minutes:g} CPU-min"})
                continue
            rec.update(trial=best["number"], value=best["value"], params=best["params"],
                       trial_cpu_seconds=best.get("cpu_seconds"),
                       trial_env_steps=best.get("env_steps"))
            raw = _level_entry(side, tcfg, best, label, b["seeds"])
            entries.append(resolve_entry(raw, len(entries), base, runs_dir))
            rec["entry"] = label
            levels.append(rec)
    by_label = {e["label"] for e in entries}
    for minutes in b["cpu_minutes"]:
        for side in b["sides"]:
            label = level_label(side["label"], minutes)
            for r in rivals_of(b):
                rival = level_label(r, minutes)
                if side["kind"] == "learner" and label in by_label and rival in by_label:
                    pairs.append([label, rival])
    return {**cfg, "entries": entries, "pairs": pairs, "budget_levels": levels}


def _level_entry(side: Mapping[str, Any], tcfg: Mapping[str, Any], trial: Mapping[str, Any],
                 label: str, seeds: Sequence[int]) -> dict[str, Any]:
    """The raw benchmark entry of a side's choice at one budget: what ``smc-gym tune`` writes
    as its best (:func:`smc_gym.agents.learning.tune.best_config`) for that trial."""
    from smc_gym.agents.learning import tune

    best = tune.best_config(tcfg, trial["params"], float(trial.get("cpu_seconds", 0.0)))
    if side["kind"] == "controller":
        return {**best, "label": label}
    best["name"] = chosen_name(tcfg["name"], trial["number"])
    path = Path(side["study"]) / "chosen" / f"{best['name']}.yaml"
    path.parent.mkdir(parents=True, exist_ok=True)
    text = yaml.safe_dump(json.loads(json.dumps(best)), sort_keys=False)
    if not path.is_file() or path.read_text() != text:
        path.write_text(text)
    return {"train": str(path), "seeds": list(seeds), "label": label}


def chosen_name(study_name: str, trial: int) -> str:
    """The run name of a learner study's choice, named by its trial: two budgets that chose
    the same trial share its run folders (``<runs-dir>/<name>/<seed>``)."""
    return f"{study_name}_t{trial:04d}"


def rivals_of(b: Mapping[str, Any]) -> list[str]:
    """A resolved ``budgets`` block's rival sides (a results.json written before ``rival``
    could be a list holds ``rival``, one label)."""
    return list(b["rivals"]) if "rivals" in b else [b["rival"]]


@dataclass(frozen=True)
class Outcome:
    """What a learner's head-to-head rows against a rival at each budget say on one suite:
    ``better`` at ``minutes``, the smallest budget it is significantly better at; ``not
    within`` the largest budget, ``minutes``, having been compared at every budget; or
    ``unmeasured`` at ``minutes``, the smallest budget with no scored comparison (a study, a
    re-training or an evaluation failed), so no smallest budget can be named. ``row``: the
    comparison at ``minutes`` (None when unmeasured). ``not_after``: the larger budgets at
    which a learner ``better`` at ``minutes`` is not better (or not measured), since a win
    that a larger budget loses again is no win "from" that budget."""

    kind: str
    minutes: float
    row: Mapping[str, Any] | None
    not_after: tuple[float, ...] = ()

    def lost(self) -> str:
        """`` (not at 100)``: the larger budgets that lose a win again, or ``""``."""
        return f" (not at {', '.join(f'{m:g}' for m in self.not_after)})" if self.not_after \
            else ""

    def words(self) -> str:
        return {"better": f"{self.minutes:g} CPU-min{self.lost()}",
                "not within": f"not within {self.minutes:g} CPU-min",
                "unmeasured": f"not measured at {self.minutes:g} CPU-min"}[self.kind]


def budget_outcome(pairs: Sequence[Mapping[str, Any]], side: str, suite: str,
                   levels: Sequence[float], rival: str) -> Outcome:
    """The smallest budget at which ``side`` is ``better`` than ``rival`` tuned with the same
    budget on ``suite`` (:class:`Outcome`), read off the report's head-to-head rows: a budget
    is passed over only once it was compared and found not better."""
    def at(minutes: float) -> Mapping[str, Any] | None:
        label, against = level_label(side, minutes), level_label(rival, minutes)
        return next((r for r in pairs if r["entry"] == label and r["reference"] == against
                     and r["suite"] == suite and Comparison.of(r.get("score")) is not None),
                    None)

    def better(row: Mapping[str, Any] | None) -> bool:
        return row is not None and Comparison.of(row["score"]).verdict == "better"

    order, row = sorted(levels), None
    for i, minutes in enumerate(order):
        row = at(minutes)
        if row is None:
            return Outcome("unmeasured", minutes, None)
        if better(row):
            return Outcome("better", minutes, row,
                           tuple(m for m in order[i + 1:] if not better(at(m))))
    return Outcome("not within", max(levels), row)


def status(cfg: Mapping[str, Any]) -> dict[str, Any]:
    """Where a budget benchmark stands, read without running or writing anything: per side,
    its study's CPU-seconds and trials, whether a process holds it, and per budget the choice
    so far (a budget larger than what the study has spent has none yet) with how many of its
    re-training runs are finished. ``left_cpu_seconds`` estimates the work still to do: each
    study's unspent budget, for each chosen learner trial its own CPU-seconds per unfinished
    re-training run, and for each choice still to be made its side's :func:`retrain_guess`
    per run (``guessed`` counts those; ``undecided`` those of sides with no trial to go by)."""
    from smc_gym.agents.learning import tune
    from smc_gym.agents.learning.train import finished_run

    b = cfg["budgets"]
    top, runs_dir = 60.0 * max(b["cpu_minutes"]), Path(b["runs_dir"])
    sides, left, retrain_left, guessed, undecided = [], 0.0, {}, 0, 0
    for side in b["sides"]:
        trials = tune.read_trials(side["study"]) or []
        spent, n_paid = tune.paid(trials)
        tcfg = tune.load(side["tune"])
        # a study its trial cap (or an exhausted grid) ended has decided every budget
        capped = n_paid >= tune.max_trials(tcfg)
        rec: dict[str, Any] = {"label": side["label"], "kind": side["kind"],
                               "spent_cpu_seconds": spent, "budget_cpu_seconds": top,
                               "trials": n_paid, "process": tune.running_process(
                                   side["study"]),
                               # running, or queued to run again first
                               "open_trial": next(({"number": t["number"],
                                                    "started": t.get("started")}
                                                   for t in trials if t["state"] in
                                                   ("RUNNING", "WAITING")), None),
                               "levels": []}
        left += 0.0 if capped else max(top - spent, 0.0)
        rec["capped"] = capped
        journal = Path(side["study"]) / "study.log"
        # how long since anything wrote the journal: a study run by code without the lock
        # shows it is alive only so
        rec["journal_age_seconds"] = time.time() - journal.stat().st_mtime \
            if journal.is_file() else None
        name = tcfg["name"]
        for minutes in b["cpu_minutes"]:
            level: dict[str, Any] = {"cpu_minutes": minutes, "trial": None}
            # a budget is decided once the study has spent it (the trial that crosses it ends
            # as that budget's study would end it)
            if spent >= 60.0 * minutes or capped:
                best = tune.within_budget(trials, 60.0 * minutes,
                                          finish_last=side["kind"] == "controller")["best"]
                if best is not None:
                    level.update(trial=best["number"], value=best["value"])
                    if side["kind"] == "learner":
                        runs = [runs_dir / chosen_name(name, best["number"]) / str(s)
                                for s in b["seeds"]]
                        finished = [r for r in runs if finished_run(r)]
                        level.update(runs=len(runs), runs_finished=len(finished))
                        for r in runs:
                            if r not in finished:
                                retrain_left[r] = float(best.get("cpu_seconds", 0.0))
            rec["levels"].append(level)
            if side["kind"] == "learner" and level["trial"] is None \
                    and not _decided(rec, level):
                guess = retrain_guess(trials)
                if guess is None:
                    undecided += 1
                else:
                    guessed += 1
                    left += guess * len(b["seeds"])
        sides.append(rec)
    return {"name": cfg["name"], "cpu_minutes": list(b["cpu_minutes"]),
            "seeds": list(b["seeds"]), "sides": sides,
            "left_cpu_seconds": left + sum(retrain_left.values()),
            "guessed": guessed, "undecided": undecided}


def retrain_guess(trials: Iterable[Mapping[str, Any]]) -> float | None:
    """What one re-training run of a choice not yet made may cost: the median CPU-seconds of
    the side's trials that ran to their end (neither pruned nor cut by the budget, which
    stopped early), or None before the first has."""
    import statistics

    whole = [t["cpu_seconds"] for t in trials if t["state"] == "COMPLETE"
             and not t.get("stopped_by_budget") and "cpu_seconds" in t]
    return float(statistics.median(whole)) if whole else None


def _decided(side: Mapping[str, Any], level: Mapping[str, Any]) -> bool:
    """Whether a :func:`status` side's study has spent ``level``'s budget (or ended)."""
    return side["capped"] or side["spent_cpu_seconds"] >= 60.0 * level["cpu_minutes"]


def _age(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.0f} min" \
        if seconds < 7200 else f"{seconds / 3600:.0f} h"


def format_status(st: Mapping[str, Any]) -> str:
    """:func:`status` as the lines ``smc-gym benchmark CONFIG --status`` prints."""
    import math

    head = ["side", "kind", "CPU-s spent", "trials", "state"] + \
        [f"@{m:g}min" for m in st["cpu_minutes"]]
    rows = []
    for s in st["sides"]:
        if s["process"] is not None:
            state = f"running (process {s['process']})"
        elif s["open_trial"] is not None:
            age = s.get("journal_age_seconds")
            state = f"trial {s['open_trial']['number']} open" + (
                f", journal {_age(age)} old" if age is not None else "")
        elif s["trials"] == 0:
            state = "not started"
        else:
            state = "done" if s["capped"] or s["spent_cpu_seconds"] >= s["budget_cpu_seconds"] \
                else "stopped"
        cells = []
        for lv in s["levels"]:
            if lv["trial"] is None:
                cells.append("no trial finished" if _decided(s, lv) else "-")
                continue
            cell = f"{math.exp(lv['value']):.4g} (#{lv['trial']})"
            if "runs" in lv:
                cell += f" {lv['runs_finished']}/{lv['runs']} runs"
            cells.append(cell)
        rows.append([s["label"], s["kind"],
                     f"{s['spent_cpu_seconds']:.0f}/{s['budget_cpu_seconds']:.0f}",
                     str(s["trials"]), state, *cells])
    widths = [max(len(r[i]) for r in [head, *rows]) for i in range(len(head))]
    lines = [f"{st['name']}: {len(st['sides'])} sides at "
             f"{', '.join(f'{m:g}' for m in st['cpu_minutes'])} CPU-min each; each learner "
             f"choice re-trained on seeds {', '.join(map(str, st['seeds']))}",
             "  ".join(h.ljust(w) for h, w in zip(head, widths, strict=True)).rstrip()]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip()
              for r in rows]
    open_ = [s for s in st["sides"] if s["process"] is None and s["open_trial"] is not None]
    lines.append("a budget's cell: the choice's validation geometric-mean cost (#trial) and its "
                 "finished re-training runs; -: the study has not spent that budget yet")
    if open_:
        lines.append("open trial: no process holds the study: a stop cut it (a resumed study "
                     "runs it again first), or code without the study lock runs it (its "
                     "journal is then recent)")
    def choices(n: int) -> str:
        return f"{n} choice{'s' if n != 1 else ''} still to make"

    their = "its" if st.get("guessed") == 1 else "their"
    guessed = f" ({choices(st['guessed'])} at {their} side's median whole trial per run, at " \
        f"most: budgets that settle on one trial share its runs)" \
        if st.get("guessed") else ""
    more = f", plus the re-training of {choices(st['undecided'])}" if st["undecided"] else ""
    lines.append(f"left: about {st['left_cpu_seconds'] / 3600:.1f} CPU-hours of tuning and "
                 f"re-training{guessed}{more}, and the evaluation")
    return "\n".join(lines)
