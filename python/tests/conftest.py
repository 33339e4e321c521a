"""Shared fixtures of the Python tests: where the sources and the fsdvln command are, a helper
that runs the command, and a small data set built once per session.

FSDVLN_SOURCE_DIR (default: the repository holding this file) and FSDVLN_BINARY (default:
SOURCE/build-dev/tools/fsdvln) point at them; CTest sets both. Tests that need the command are
skipped, saying so, when neither names one that exists.
"""

import os
import pathlib
import subprocess

import pytest


def _source_dir():
    return pathlib.Path(os.environ.get("FSDVLN_SOURCE_DIR") or
                        pathlib.Path(__file__).resolve().parents[2])


@pytest.fixture(scope="session")
def source_dir():
    """The source tree (models/, scenarios/, worlds/examples/, ...)."""
    return _source_dir()


@pytest.fixture(scope="session")
def fsdvln_binary(source_dir):
    """The fsdvln command; skips the test when there is none."""
    named = os.environ.get("FSDVLN_BINARY")
    if named:
        path = pathlib.Path(named)
        # Named but missing is a broken set-up, not a reason to skip quietly.
        if not path.is_file():
            pytest.fail("FSDVLN_BINARY=%s: no such file" % named)
        return path
    path = source_dir / "build-dev" / "tools" / "fsdvln"
    if not path.is_file():
        pytest.skip("needs the fsdvln command: set FSDVLN_BINARY or build %s" % path)
    return path


@pytest.fixture(scope="session")
def run_fsdvln(fsdvln_binary):
    """run_fsdvln(*args, cwd=None, check=False, timeout=600) -> subprocess.CompletedProcess
    (text stdout and stderr). With check=True a non-zero exit fails the test, showing the
    command and its stderr."""

    def run(*args, cwd=None, check=False, timeout=600):
        command = [str(fsdvln_binary)] + [os.fspath(a) for a in args]
        done = subprocess.run(command, cwd=cwd, capture_output=True, text=True, timeout=timeout)
        if check and done.returncode != 0:
            pytest.fail("%s exited %d:\n%s" % (" ".join(command), done.returncode, done.stderr))
        return done

    return run


@pytest.fixture(scope="session")
def demo_data(run_fsdvln, source_dir, tmp_path_factory):
    """A 40-episode data set (seed 7) of the downtown and harbor example worlds, built once:
    32 train, 4 val_seen and 4 val_unseen (harbor) episodes, vocab.json, manifest.json,
    worlds/. A pathlib.Path; treat it as read-only."""
    out = tmp_path_factory.mktemp("demo_data") / "ds"
    examples = source_dir / "worlds" / "examples"
    run_fsdvln("dataset", "build", "--worlds", examples / "downtown.json",
               examples / "harbor.json", "--episodes", "40", "--seed", "7", "--quiet",
               "--out", out, check=True)
    return out
