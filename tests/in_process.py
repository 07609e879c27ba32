"""The ``smc-gym`` CLI run in the test's own process (``main(argv)``), with its exit code and
what it printed: shared by the test files that check the CLI's output and its errors."""

from __future__ import annotations

from smc_gym.agents.cli import main


def run(capsys, *argv):
    """(exit code, stdout, stderr) of ``smc-gym *argv``."""
    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line_exit_2(capsys, argv, needle):
    """``smc-gym argv`` exits 2 with one line on stderr that contains ``needle`` and no
    traceback; that line."""
    code, out, err = run(capsys, *argv)
    assert code == 2, err
    assert needle in err, err
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err, err
    return err
