"""The examples run: random_agent.py and torch_policy.py write evaluation folders that
`fsdvln table --eval` includes, and torch_policy.py (the C++ slow system, the PyTorch twin as
the fast system, the C++ agent's noise) flies the flights of `fsdvln eval --policy fsd`."""

import json
import os
import subprocess
import sys

import pytest

fsdvln = pytest.importorskip("fsdvln")
if not fsdvln.HAVE_CORE:
    pytest.skip("needs the compiled module fsdvln._core", allow_module_level=True)


def example(source_dir, name, *args):
    return subprocess.run([sys.executable, str(source_dir / "python" / "examples" / name)] +
                          [os.fspath(a) for a in args], capture_output=True, text=True,
                          timeout=600, env=dict(os.environ, PYTHONDONTWRITEBYTECODE="1"))


def lines(path):
    return [json.loads(l) for l in path.read_text().splitlines()]


@pytest.mark.parametrize("name", ["random_agent.py", "torch_policy.py"])
def test_examples_say_how_they_are_used_and_refuse_bad_input(source_dir, tmp_path, name):
    if name == "torch_policy.py":
        pytest.importorskip("torch")
    done = example(source_dir, name, "--help")
    assert done.returncode == 0 and "--data" in done.stdout and "--out" in done.stdout
    args = ["--data", tmp_path / "missing.jsonl", "--out", tmp_path / "out"]
    if name == "torch_policy.py":
        args += ["--model", source_dir / "models" / "fsd-default.safetensors"]
    done = example(source_dir, name, *args)
    assert done.returncode == 1
    assert done.stderr.strip().splitlines() == [
        name[:-3] + ": error: %s: no such file" % (tmp_path / "missing.jsonl")]
    assert not (tmp_path / "out").exists()


def test_random_agent_is_a_row_of_table_1(source_dir, demo_data, run_fsdvln, tmp_path):
    out = tmp_path / "random_py"
    done = example(source_dir, "random_agent.py", "--data", demo_data / "val_unseen.jsonl",
                   "--out", out, "--seed", "3", "--quiet")
    assert done.returncode == 0, done.stderr
    mine = lines(out / "episodes.jsonl")
    assert [l["index"] for l in mine] == list(range(4))
    again = tmp_path / "again"
    example(source_dir, "random_agent.py", "--data", demo_data / "val_unseen.jsonl", "--out",
            again, "--seed", "3", "--quiet")
    assert (again / "episodes.jsonl").read_bytes() == (out / "episodes.jsonl").read_bytes()
    run_fsdvln("table", "1", "--data", demo_data, "--splits", "val_unseen", "--rows", "oracle",
               "--eval", "random_py=%s" % out, "--out", tmp_path / "table", "--quiet",
               check=True)
    table = json.loads((tmp_path / "table" / "table1.json").read_text())
    rows = {r["row"]: r for r in table["rows"]}
    assert rows["random_py"]["policy"] == "python:random_agent"
    assert rows["random_py"]["episodes"] == 4
    successes = sum(l["metrics"]["success"] for l in mine)
    assert rows["random_py"]["success_rate_ci95"]["successes"] == successes
    assert rows["oracle"]["metrics"]["success_rate"] == 1.0
    assert "random_py" in (tmp_path / "table" / "table1.md").read_text()


def test_torch_policy_flies_the_flights_of_fsdvln_eval(source_dir, run_fsdvln, tmp_path):
    pytest.importorskip("torch")
    data = source_dir / "bench" / "episodes" / "val_unseen_24.jsonl"
    model = source_dir / "models" / "fsd-default.safetensors"
    done = example(source_dir, "torch_policy.py", "--data", data, "--model", model, "--limit",
                   "8", "--seed", "5", "--out", tmp_path / "torch", "--quiet")
    assert done.returncode == 0, done.stderr
    run_fsdvln("eval", "--data", data, "--policy", "fsd", "--model", model, "--limit", "8",
               "--seed", "5", "--out", tmp_path / "cxx", "--quiet", check=True)
    cxx = lines(tmp_path / "cxx" / "episodes.jsonl")
    for line in cxx:  # the dual-system runtime's own fields
        for key in ("hover_s", "vlsf_age_mean", "stale_actions"):
            line.pop(key)
    mine = lines(tmp_path / "torch" / "episodes.jsonl")
    assert mine == cxx
    assert len({l["reason"] for l in mine}) > 1 or len({l["steps"] for l in mine}) > 1
