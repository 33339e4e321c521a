"""The package without its compiled half: the readers work from the source tree alone (standard
library and NumPy), and Env says what is missing instead of failing obscurely."""

import os
import subprocess
import sys

SCRIPT = r"""
import sys
sys.modules["torch"] = None  # the readers must not need it either
import fsdvln
assert not fsdvln.HAVE_CORE
m = fsdvln.load_model(sys.argv[1])
assert m.tensors and all(hasattr(t, "shape") for t in m.tensors.values())
w = fsdvln.load_world(sys.argv[2])
assert len(w["buildings"]) > 0
try:
    fsdvln.Env(sys.argv[2], start=(0, 0, 20))
except ImportError as e:
    print(e)
else:
    raise SystemExit("Env started without the compiled module")
"""


def test_readers_work_without_the_compiled_module(source_dir):
    env = dict(os.environ, PYTHONPATH=str(source_dir / "python"), PYTHONDONTWRITEBYTECODE="1")
    done = subprocess.run(
        [sys.executable, "-c", SCRIPT, str(source_dir / "models" / "fsd-default.safetensors"),
         str(source_dir / "worlds" / "examples" / "demo.json")],
        capture_output=True, text=True, env=env, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "fsdvln.Env needs the compiled module fsdvln._core" in done.stdout
    assert "-DFSDVLN_PYTHON=ON" in done.stdout
