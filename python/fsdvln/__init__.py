"""fsdvln from Python: the simulator as a Gymnasium-style environment (Env, on the compiled
module fsdvln._core) and readers for every file fsdvln writes (standard library and NumPy only,
so they work without the compiled module). The manual: docs/python.md."""

from .readers import *  # noqa: F401,F403
from .readers import __all__ as _reader_names
from .env import Box, Discrete, Env, Reward  # noqa: F401
from .evaluation import EvalWriter  # noqa: F401

try:
    from ._core import SlowEncoder, bench_runner, fast_noise, fast_sample, mix_seed, version  # noqa: F401

    HAVE_CORE = True
except ImportError as _error:  # the readers work without it; Env says why it cannot start
    HAVE_CORE = False
    _core_error = str(_error)

    def __getattr__(name):
        if name in ("SlowEncoder", "fast_sample", "fast_noise", "mix_seed", "bench_runner",
                    "version"):
            raise ImportError(
                "fsdvln." + name + " needs the compiled module fsdvln._core, which is not "
                "importable here (" + _core_error + "): build fsdvln with -DFSDVLN_PYTHON=ON and "
                "put BUILD/python on PYTHONPATH (docs/python.md)")
        raise AttributeError("module 'fsdvln' has no attribute '" + name + "'")

__all__ = list(_reader_names) + ["Box", "Discrete", "Env", "Reward", "EvalWriter",
                                 "SlowEncoder", "fast_sample", "fast_noise", "mix_seed", "bench_runner",
                                 "HAVE_CORE"]
