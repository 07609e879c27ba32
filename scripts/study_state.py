"""Keep a budget benchmark's studies under way in the checkout, so a fresh clone resumes them.

    python -m scripts.study_state save CONFIG [--runs-dir runs] [--dir studies] [--root .]
    python -m scripts.study_state restore CONFIG [--runs-dir runs] [--dir studies] [--root .]
    python -m scripts.study_state run CONFIG [--jobs 1] [--every 20] [--commit] [...]

A budget benchmark (docs/budgets.md) runs for CPU-hours: longer than a session, and a machine
that stops loses its runs folder. ``save`` writes what resumes it into ``<dir>/<benchmark>/``,
small enough to commit while it runs:

- each side's Optuna journal (``study.log``, append-only) as ``<side>/journal/NNNNN.xz``,
  :data:`CHUNK_LINES` records a chunk; a saved chunk is written again only if its records
  changed, so a commit after a save adds the chunks that grew (a 21 000-trial SMC study: 34
  MB of journal, about 2 MB of chunks). ``journal.json`` lists each chunk's records and
  SHA-256, and that of the whole. A record the study is still writing (no newline yet) is
  left out: the study resumes without it, as it would after a stop;
- each side's ``code.json``, ``config.yaml`` and ``sessions.json`` (the code digest and the
  config that refuse another code's or config's trials, and the loads of its sessions);
- every finished re-training run of a side's choices (``<runs-dir>/<study>_tNNNN/<seed>/``,
  :func:`smc_gym.agents.learning.train.finished_run`) as ``retrained/<run>/<seed>/``, whole
  but for its TensorBoard logs and checkpoint (about 0.3 MB), so a resumed benchmark reuses it.

Paths inside the checkout the study ran in (``--root``, the current directory: a learner
study's config names its train config, a trial its run folder) are saved as
``{checkout}/...`` and restored under the checkout restored into, so the saved state names no
machine's paths and a clone elsewhere resumes it (a study's ``config.yaml`` must equal the one
its tune config resolves to there). Binary files (models) are copied as they are.

``restore`` puts them back into ``<runs-dir>``: a side's journal where its study has none or
holds a prefix of the saved one (a local study that has gone further is kept), a finished run
where the runs folder lacks it. It refuses, in one line and before it writes anything, a study
a process holds and a local journal that is neither a prefix nor an extension of the saved one
(two runs of one study parted: say which to keep by moving the other away). The benchmark's
own checks then apply as on any resume: a study started by other code is refused.

``run`` does the three in one: it restores, runs ``smc-gym benchmark CONFIG --jobs N`` (its
progress bars as they are), saves every ``--every`` minutes and once more when the benchmark
ends or is stopped (Ctrl-C reaches it as it would, SIGTERM is passed on), and with
``--commit`` commits ``<dir>/<benchmark>/`` alone after each save (``git commit --
<dir>/<benchmark>``: nothing else staged or changed in that checkout goes with it). A save
waits out a git lock another process holds (two studies saving into one checkout at once);
one that fails is one line naming git's message, and the benchmark goes on. It exits with
the benchmark's code.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import lzma
import shutil
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Mapping, Sequence
from functools import partial
from pathlib import Path
from typing import Any

from smc_gym.agents.core.io import atomic_write_bytes, atomic_write_text

#: journal records per saved chunk: a chunk of the contact SMC study (about 8 records a trial)
#: holds some 2 500 trials, 4.0 MB raw and 0.2 MB compressed
CHUNK_LINES = 20_000
#: a side's files saved beside its journal
SIDE_FILES = ("code.json", "config.yaml", "sessions.json")
#: a run folder's parts not saved: TensorBoard's event files and the periodic checkpoint are
#: for reading or watching a run, and a finished run that a benchmark reuses reads neither
SKIP_IN_RUN = ("tb", "checkpoint")


#: what a path inside the checkout starts with in the saved state
CHECKOUT = b"{checkout}/"
#: a run folder's text files, whose paths are saved as :data:`CHECKOUT` paths
TEXT_SUFFIXES = (".json", ".yaml", ".txt", ".csv")


class StateError(Exception):
    """A save or restore that cannot go on, in one line."""


def complete_records(data: bytes) -> bytes:
    """``data`` up to and including its last newline: a journal's finished records."""
    end = data.rfind(b"\n")
    return data[:end + 1] if end >= 0 else b""


def portable(data: bytes, root: Path) -> bytes:
    """``data`` with the paths inside checkout ``root`` written as :data:`CHECKOUT` paths."""
    return data.replace(f"{root}/".encode(), CHECKOUT)


def localized(data: bytes, root: Path) -> bytes:
    """:func:`portable` undone for checkout ``root`` (which may be another than the saved one)."""
    return data.replace(CHECKOUT, f"{root}/".encode())


def _chunks(data: bytes, chunk_lines: int) -> Iterator[bytes]:
    """``data`` (finished records, each ending in a newline) in chunks of ``chunk_lines``."""
    lines = [line + b"\n" for line in data.split(b"\n")[:-1]]
    for i in range(0, len(lines), chunk_lines):
        yield b"".join(lines[i:i + chunk_lines])


def _sha(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def save_journal(journal: Path, dest: Path, root: Path, chunk_lines: int = CHUNK_LINES) -> int:
    """Write ``journal``'s finished records into ``dest`` as chunks, its paths inside checkout
    ``root`` made :func:`portable`; return how many records. Chunks whose records are saved
    already are left as they are (their bytes do not change, so a commit carries only the
    chunks that grew)."""
    data = portable(complete_records(journal.read_bytes()), root)
    manifest = dest / "journal.json"
    old = json.loads(manifest.read_text()) if manifest.is_file() else {"chunks": []}
    old_sha = {c["file"]: c["sha256"] for c in old["chunks"]}
    dest.mkdir(parents=True, exist_ok=True)
    chunks = []
    for i, chunk in enumerate(_chunks(data, chunk_lines)):
        name, sha = f"{i:05d}.xz", _sha(chunk)
        if old_sha.get(name) != sha or not (dest / name).is_file():
            packed = lzma.compress(chunk, preset=6)
            atomic_write_bytes(dest / name, lambda tmp, b=packed: Path(tmp).write_bytes(b))
        chunks.append({"file": name, "records": chunk.count(b"\n"), "sha256": sha})
    for stale in set(old_sha) - {c["file"] for c in chunks}:
        (dest / stale).unlink(missing_ok=True)
    records = sum(c["records"] for c in chunks)
    atomic_write_text(manifest, json.dumps({"records": records, "sha256": _sha(data),
                                            "chunk_lines": chunk_lines, "chunks": chunks},
                                           indent=1) + "\n")
    return records


def load_journal(src: Path) -> bytes:
    """The journal :func:`save_journal` wrote into ``src`` (its paths :func:`portable`),
    checked against its SHA-256."""
    manifest = src / "journal.json"
    if not manifest.is_file():
        raise StateError(f"{src}: no journal.json; save it with `python -m scripts.study_state "
                         f"save`")
    m = json.loads(manifest.read_text())
    parts = []
    for c in m["chunks"]:
        try:
            chunk = lzma.decompress((src / c["file"]).read_bytes())
        except (OSError, lzma.LZMAError) as exc:
            raise StateError(f"{src / c['file']}: unreadable ({exc}); check out the saved "
                             f"state again") from None
        if _sha(chunk) != c["sha256"]:
            raise StateError(f"{src / c['file']}: its records do not match journal.json; check "
                             f"out the saved state again")
        parts.append(chunk)
    data = b"".join(parts)
    if _sha(data) != m["sha256"]:
        raise StateError(f"{src}: the chunks do not add up to the saved journal; check out "
                         f"the saved state again")
    return data


def _sides(cfg: Mapping[str, Any]) -> list[dict[str, Any]]:
    from smc_gym.agents.learning import tune

    b = cfg.get("budgets")
    if not b:
        raise StateError(f"benchmark {cfg['name']!r} has no budgets block: only a budget "
                         f"axis's studies are saved")
    return [{**s, "name": tune.load(s["tune"])["name"]} for s in b["sides"]]


def _runs(runs_dir: Path, study_name: str) -> list[Path]:
    """A side's finished re-training runs: ``<runs-dir>/<study>_tNNNN/<seed>/``."""
    from smc_gym.agents.learning.train import finished_run

    return sorted(r for d in runs_dir.glob(f"{study_name}_t[0-9][0-9][0-9][0-9]")
                  for r in d.iterdir() if r.is_dir() and finished_run(r))


def _copy_file(src: Path, dest: Path, convert: Callable[[bytes], bytes]) -> None:
    """A file copied with ``convert`` applied to its paths if it is text, as it is if not."""
    if src.suffix in TEXT_SUFFIXES:
        dest.write_bytes(convert(src.read_bytes()))
    else:
        shutil.copy2(src, dest)


def _copy_run(src: Path, dest: Path, convert: Callable[[bytes], bytes]) -> None:
    """A run folder copied whole but for :data:`SKIP_IN_RUN`, built beside ``dest`` and moved
    in: a copy a stop cuts short is never taken for a finished run."""
    tmp = dest.with_name(f".{dest.name}.partial")
    shutil.rmtree(tmp, ignore_errors=True)
    shutil.copytree(src, tmp, ignore=shutil.ignore_patterns(*SKIP_IN_RUN),
                    copy_function=lambda a, b: _copy_file(Path(a), Path(b), convert))
    shutil.rmtree(dest, ignore_errors=True)
    tmp.rename(dest)


def save(cfg: Mapping[str, Any], to: Path, root: Path) -> list[str]:
    """Save ``cfg``'s studies and finished re-training runs, run in checkout ``root``, into
    ``to/<benchmark>/``; one line per side saying what."""
    sides = _sides(cfg)
    runs_dir, base, said = Path(cfg["budgets"]["runs_dir"]), to / cfg["name"], []
    to_saved = partial(portable, root=root)
    for side in sides:
        study, dest = Path(side["study"]), base / side["label"]
        journal = study / "study.log"
        if not journal.is_file():
            said.append(f"{side['label']}: not started")
            continue
        records = save_journal(journal, dest / "journal", root)
        for f in SIDE_FILES:
            if (study / f).is_file():
                _copy_file(study / f, dest / f, to_saved)
        runs = _runs(runs_dir, side["name"])
        for r in runs:
            target = base / "retrained" / r.parent.name / r.name
            if not (target / "compute.json").is_file() or (target / "compute.json").read_bytes() \
                    != to_saved((r / "compute.json").read_bytes()):
                target.parent.mkdir(parents=True, exist_ok=True)
                _copy_run(r, target, to_saved)
        said.append(f"{side['label']}: {records} journal records, {len(runs)} finished runs")
    return said


def restore(cfg: Mapping[str, Any], src: Path, root: Path) -> list[str]:
    """Put the state :func:`save` wrote in ``src/<benchmark>/`` back into the runs folder of
    checkout ``root``; one line per side saying what. Every side is checked before anything is
    written."""
    from smc_gym.agents.learning import tune
    from smc_gym.agents.learning.train import finished_run

    sides = _sides(cfg)
    runs_dir, base = Path(cfg["budgets"]["runs_dir"]), src / cfg["name"]
    if not base.is_dir():
        raise StateError(f"{base}: no saved state of benchmark {cfg['name']!r}; save it with "
                         f"`python -m scripts.study_state save`")
    plan = []
    for side in sides:
        study, saved_dir = Path(side["study"]), base / side["label"]
        if not (saved_dir / "journal" / "journal.json").is_file():
            plan.append((side, None, "nothing saved"))
            continue
        saved = load_journal(saved_dir / "journal")
        pid = tune.running_process(study)
        if pid is not None:
            raise StateError(f"study {str(study)!r} is held by process {pid}; restore when it "
                             f"has stopped")
        local = (study / "study.log").read_bytes() if (study / "study.log").is_file() else b""
        local = portable(complete_records(local), root)
        if local.startswith(saved):
            plan.append((side, None, "kept: the local study has as much or more"))
        elif saved.startswith(local):
            records = saved.count(b"\n")
            plan.append((side, saved, f"restored {records} journal records"))
        else:
            raise StateError(f"study {str(study)!r}: its journal and the saved one "
                             f"({saved_dir}) have parted; move the one not to keep away")
    said = []
    to_local = partial(localized, root=root)
    for side, saved, what in plan:
        study, saved_dir = Path(side["study"]), base / side["label"]
        if saved is not None:
            study.mkdir(parents=True, exist_ok=True)
            for f in SIDE_FILES:
                if (saved_dir / f).is_file():
                    _copy_file(saved_dir / f, study / f, to_local)
            data = to_local(saved)
            atomic_write_bytes(study / "study.log", lambda tmp, b=data: Path(tmp).write_bytes(b))
        said.append(f"{side['label']}: {what}")
    copied = 0
    for run in sorted((base / "retrained").glob("*/*")):
        target = runs_dir / run.parent.name / run.name
        if run.is_dir() and not finished_run(target):
            target.parent.mkdir(parents=True, exist_ok=True)
            _copy_run(run, target, to_local)
            copied += 1
    said.append(f"re-training runs: {copied} restored")
    return said


def _git(args: Sequence[str], tries: int, wait_s: float) -> subprocess.CompletedProcess:
    """Run git, waiting out another process's hold of the checkout's index (``index.lock``:
    two studies saving into one checkout at once) up to ``tries`` times, ``wait_s`` apart."""
    done = subprocess.run(list(args), capture_output=True, text=True)
    for _ in range(tries - 1):
        if done.returncode != 128 or "index.lock" not in done.stderr:
            break
        time.sleep(wait_s)
        done = subprocess.run(list(args), capture_output=True, text=True)
    return done


def commit(state: Path, when: str, tries: int = 20, wait_s: float = 3.0) -> str:
    """Commit ``state`` (a benchmark's saved folder) alone in the git checkout holding it; what
    was done, in a few words. A lock another git process holds is waited out (``tries`` times,
    ``wait_s`` apart); any other failure, or a lock held longer, raises with git's message."""
    git = ["git", "-C", str(state.parent)]

    def checked(*args: str, ok: tuple[int, ...] = (0,)) -> int:
        done = _git([*git, *args], tries, wait_s)
        if done.returncode not in ok:
            raise subprocess.CalledProcessError(done.returncode, [*git, *args], done.stdout,
                                                done.stderr)
        return done.returncode

    checked("add", "--", state.name)
    if checked("diff", "--cached", "--quiet", "--", state.name, ok=(0, 1)) == 0:
        return "nothing new to commit"
    checked("commit", "-q", "-m", f"{state.parent.name}: the state of {state.name} under way, "
            f"{when}", "--", state.name)
    return "committed"


def _git_checkout(path: Path) -> bool:
    return subprocess.run(["git", "-C", str(path), "rev-parse", "--git-dir"],
                          capture_output=True).returncode == 0


def run(cfg: Mapping[str, Any], config: str, state_dir: Path, root: Path, jobs: int,
        every_minutes: float, do_commit: bool, log: Callable[[str], None],
        benchmark_args: Sequence[str] = ()) -> int:
    """Restore, run the benchmark, save every ``every_minutes`` and at its end (and commit
    with ``do_commit``); the benchmark's exit code."""
    if do_commit and not _git_checkout(state_dir):
        raise StateError(f"--commit: {state_dir} is in no git checkout; drop --commit or give "
                         f"a --dir inside one")
    if (state_dir / cfg["name"]).is_dir():
        for line in restore(cfg, state_dir, root):
            log(line)

    def keep(when: str) -> None:
        try:
            said = save(cfg, state_dir, root)
            done = commit(state_dir / cfg["name"], when) if do_commit else "saved"
        except (OSError, StateError, subprocess.CalledProcessError) as exc:
            # the benchmark goes on: the next save may succeed (a lock held past the wait)
            detail = (getattr(exc, "stderr", None) or "").strip().rpartition("\n")[2]
            log(f"{when}: not saved ({type(exc).__name__}: {exc}{'; ' + detail if detail else ''})")
            return
        log(f"{when}: {done} ({'; '.join(said)})")

    cmd = [sys.executable, "-m", "smc_gym.agents.cli", "benchmark", config, "--jobs", str(jobs),
           "--runs-dir", cfg["budgets"]["runs_dir"], *benchmark_args]
    child = subprocess.Popen(cmd)
    # Ctrl-C reaches the benchmark itself (one process group); SIGTERM is passed on, and this
    # process saves once more when the benchmark has stopped
    old = {signal.SIGINT: signal.signal(signal.SIGINT, lambda *_: None),
           signal.SIGTERM: signal.signal(signal.SIGTERM,
                                         lambda signum, _f: child.send_signal(signum))}
    try:
        while True:
            try:
                rc = child.wait(timeout=60.0 * every_minutes)
                break
            except subprocess.TimeoutExpired:
                keep(time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()))
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        if child.poll() is None:  # an error here: the benchmark is not left running unsaved
            child.terminate()
            child.wait()
    keep(time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()) + ", the benchmark ended")
    return rc


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m scripts.study_state", description=__doc__,
                                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("action", choices=("save", "restore", "run"))
    p.add_argument("config", help="a benchmark config with a budgets block")
    p.add_argument("--runs-dir", default="runs", help="the benchmark's --runs-dir")
    p.add_argument("--dir", default="studies",
                   help="where the state is kept (committed): <dir>/<benchmark>/")
    p.add_argument("--root", default=".",
                   help="the checkout the benchmark runs in (its paths are saved relative to it)")
    p.add_argument("--jobs", type=int, default=1, help="run: the benchmark's --jobs")
    p.add_argument("--every", type=float, default=20.0,
                   help="run: minutes between two saves (default 20)")
    p.add_argument("--commit", action="store_true",
                   help="run: commit <dir>/<benchmark>/ alone after each save")
    p.add_argument("--out-dir", help="run: the benchmark's --out-dir")
    args = p.parse_args(argv)
    if args.jobs < 1 or not args.every > 0:
        p.error(f"--jobs must be at least 1 and --every positive, got {args.jobs} and "
                f"{args.every}")
    from smc_gym.agents.benchmark.config import load_config
    from smc_gym.config import ConfigError

    try:
        cfg = load_config(args.config, runs_dir=args.runs_dir)
        root = Path(args.root).resolve()
        if args.action == "run":
            return run(cfg, args.config, Path(args.dir).resolve(), root, args.jobs, args.every,
                       args.commit, lambda line: print(f"{cfg['name']}: {line}", flush=True),
                       ["--out-dir", args.out_dir] if args.out_dir else [])
        said = (save if args.action == "save" else restore)(cfg, Path(args.dir), root)
    except (StateError, ConfigError) as exc:
        print(f"study_state: {exc}", file=sys.stderr)
        return 2
    for line in said:
        print(f"{cfg['name']}: {line}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
