"""smc_gym.agents.core.provenance: a digest follows the code a result runs, and only that code.

Each case edits a copy of the source tree (never the checkout) and checks which digests move."""

from __future__ import annotations

import shutil
import sys
from pathlib import Path

import pytest

from smc_gym.agents.core import provenance as pv

TASKS = ("contact", "bilateral", "piezo")


def _learning(task: str) -> list[str]:
    return pv.roots_for(task, (*pv.EPISODE_ROOTS, *pv.LEARNING_ROOTS))


@pytest.fixture
def tree(tmp_path, monkeypatch):
    """A copy of the three packages' Python files, which the digests then read."""
    dirs = {}
    for name, folder in pv._package_dirs().items():
        dest = tmp_path / name.replace(".", "_")
        shutil.copytree(folder, dest, ignore=lambda d, files: [
            f for f in files if not (f.endswith(".py") or (Path(d) / f).is_dir())
            or f == "__pycache__"])
        dirs[name] = dest
    monkeypatch.setattr(pv, "_package_dirs", lambda: dirs)
    return dirs


def _digests(roots_of) -> dict[str, str]:
    return {t: pv.source_digest(pv.module_closure(roots_of(t), t)) for t in TASKS}


def _touch(path: Path) -> None:
    path.write_text(path.read_text() + "\n# an edit\n")


def test_a_task_leaves_out_the_other_tasks_packages():
    contact = pv.module_closure(_learning("contact"), "contact")
    assert "smc_gym.contact.physics" in contact and "smc_gym.baselines.contact" in contact
    assert not [m for m in contact if pv.task_of(m) not in (None, "contact")]
    # ... unless its own code imports them: the piezo SMC is the contact SMC's compiled law
    assert "smc_gym.baselines.contact" in pv.module_closure(_learning("piezo"), "piezo")


def test_report_only_modules_are_left_out():
    for task in TASKS:
        found = pv.module_closure(_learning(task), task)
        assert "smc_gym.agents.learning.train" in found
        assert "smc_gym.agents.core.selection" in found  # checkpoints are chosen by it
        assert "smc_gym.agents.core.stats" not in found
        assert not [m for m in found if m.endswith((".plot", ".plots"))]


def test_an_edit_to_one_tasks_physics_moves_that_task_only(tree):
    before = _digests(_learning)
    _touch(tree["smc_gym"] / "piezo" / "physics.py")
    after = _digests(_learning)
    assert after["piezo"] != before["piezo"]
    assert after["contact"] == before["contact"] and after["bilateral"] == before["bilateral"]


def test_an_edit_to_shared_physics_moves_every_task(tree):
    before = _digests(_learning)
    _touch(tree["smc_gym"] / "kernel.py")
    after = _digests(_learning)
    assert all(after[t] != before[t] for t in TASKS)


def test_the_verdict_statistics_move_nothing_and_learning_code_moves_runs_only(tree):
    episodes, learning = _digests(pv.roots_for), _digests(_learning)
    _touch(tree["smc_gym.agents"] / "core" / "stats.py")
    assert _digests(pv.roots_for) == episodes and _digests(_learning) == learning
    _touch(tree["smc_gym.agents"] / "learning" / "train.py")
    assert _digests(pv.roots_for) == episodes  # a baseline's episodes do not train
    assert all(_digests(_learning)[t] != learning[t] for t in TASKS)


def test_a_lazy_import_inside_a_function_counts(tree):
    rollout = tree["smc_gym.agents"] / "core" / "rollout.py"
    assert "smc_gym.agents.core.seeds" not in pv.module_closure(pv.roots_for("contact"),
                                                                "contact")
    rollout.write_text(rollout.read_text()
                       + "\n\ndef _late():\n    from smc_gym.agents.core import seeds\n")
    assert "smc_gym.agents.core.seeds" in pv.module_closure(pv.roots_for("contact"), "contact")


def test_names_not_paths_are_hashed(tree):
    """The checkout and the wheel lay the packages out differently; the digest is the same."""
    found = pv.module_closure(pv.roots_for("contact"), "contact")
    assert all(m.startswith("smc_gym") for m in found)
    assert pv.module_file("smc_gym.baselines.contact") == tree["smc_gym.baselines"] / "contact.py"
    assert pv.module_file("smc_gym.contact.physics.SIGNALS") is None  # an attribute


def test_an_imported_module_edited_during_a_run_keeps_the_digest_of_the_code_running(
        tree, monkeypatch):
    """A long run stamps what it writes with the code it imported: a file edited on disk while
    it runs does not change its digest in that process (the next process sees the edit); a
    file of a module it never imported is read as it is."""
    import types

    kernel = tree["smc_gym"] / "kernel.py"
    running = types.ModuleType("smc_gym.kernel")
    running.__file__ = str(kernel)  # this process runs the copy in the tree
    monkeypatch.setitem(sys.modules, "smc_gym.kernel", running)
    monkeypatch.setattr(pv, "_READ", {})
    before = _digests(_learning)
    _touch(kernel)
    assert _digests(_learning) == before
    monkeypatch.setattr(pv, "_READ", {})  # a new process
    now = _digests(_learning)
    assert all(now[t] != before[t] for t in TASKS)
    # a module this process did not import from that file: read as it is now
    _touch(tree["smc_gym"] / "piezo" / "physics.py")
    assert _digests(_learning)["piezo"] != now["piezo"]
