"""EvalWriter: the evaluation folder of a policy flown from Python, holding the same
`episodes.jsonl` lines as `fsdvln eval` writes (docs/formats.md, "Evaluation folder"), so that
`fsdvln table 1 --eval ROW=DIR` puts it beside the built-in rows. Standard library only."""

import hashlib
import json
import os
import shutil

SCHEMA = "fsdvln.python_eval/1"
_OWN = ("schema", "policy", "data", "episodes", "convention")


def _line(obj):
    # The C++ writes compact JSON, UTF-8 as it is, doubles in their shortest form: so does this.
    return json.dumps(obj, separators=(",", ":"), ensure_ascii=False, allow_nan=False)


def _sha256(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class EvalWriter:
    """EvalWriter(out, data, policy, force=False): collects one line per finished episode
    (add(env) after its last step) and writes OUT/episodes.jsonl (index order) and
    OUT/summary.json (`fsdvln.python_eval/1`: policy, data file and SHA-256, episodes,
    convention) at close(). Built in a hidden staging folder beside OUT and renamed into place,
    so an interrupted run leaves nothing half-written; `force` replaces only an earlier folder
    of this kind. Use as a context manager: leaving the block by an exception writes nothing."""

    def __init__(self, out, data, policy, force=False, extra=None):
        self.out = os.path.abspath(os.fspath(out))
        self.data = os.path.abspath(os.fspath(data))
        self.policy = str(policy)
        self.extra = dict(extra or {})
        if not os.path.isfile(self.data):
            raise ValueError("%s: %s" % (data, "expected an episode file, got a directory"
                                         if os.path.isdir(self.data) else "no such file"))
        taken = sorted(set(self.extra) & set(_OWN))
        if taken:
            raise ValueError("EvalWriter: extra: expected keys other than the summary's own (%s), "
                             "got %s" % (", ".join(_OWN), ", ".join(taken)))
        if os.path.exists(self.out):
            if not force:
                raise ValueError("%s: exists (use force=True to replace an earlier Python "
                                 "evaluation)" % out)
            if not _is_python_eval(self.out):
                raise ValueError("%s: not a Python evaluation folder (its summary.json is not %s): "
                                 "refusing to replace it" % (out, SCHEMA))
        self.force = force
        parent, name = os.path.split(self.out)
        if not os.path.isdir(parent):
            raise ValueError("%s: the parent folder %s does not exist" % (out, parent))
        self._staging = os.path.join(parent, "." + name + ".staging")
        self._lines = {}
        self._convention = None

    def add(self, env):
        """The line of env's current episode, which must have ended (or whose policy fell
        silent: then `reason` is null, as `fsdvln eval` writes it)."""
        sim = env._live()
        record = env._last_record()
        if record is None or env._episode is None:
            raise ValueError("EvalWriter.add: the Env has no episode (reset() it first)")
        if not os.path.samefile(env.path, self.data):
            raise ValueError("EvalWriter.add: the Env flies %s, this writer's episodes are %s"
                             % (env.path, self.data))
        metrics = sim.metrics()
        if metrics is None:
            raise ValueError("EvalWriter.add: episode %d has no goal, so no metrics" % env.index)
        metrics = json.loads(metrics)
        if self._convention is None:
            self._convention = metrics["convention"]
        elif metrics["convention"] != self._convention:
            raise ValueError("EvalWriter.add: episode %d is in the %s convention, the others in %s"
                             % (env.index, metrics["convention"], self._convention))
        index = env.index
        if index in self._lines:
            raise ValueError("EvalWriter.add: episode %d was added already" % index)
        self._lines[index] = _line({
            "index": index,
            "episode_id": env._episode["episode_id"],
            "world": env._episode["world"],
            "metrics": metrics,
            "steps": len(sim.actions()),
            "reason": record["reason"],
        })
        return len(self._lines)

    def close(self):
        """Writes the folder; returns its path."""
        try:
            return self._write()
        except BaseException:
            if os.path.exists(self._staging):
                shutil.rmtree(self._staging)
            raise

    def _write(self):
        if os.path.exists(self._staging):
            shutil.rmtree(self._staging)
        os.makedirs(self._staging)
        with open(os.path.join(self._staging, "episodes.jsonl"), "w", encoding="utf-8") as f:
            for index in sorted(self._lines):
                f.write(self._lines[index] + "\n")
        with open(self.data, "rb") as f:
            in_file = sum(1 for line in f if line.strip())
        summary = {"schema": SCHEMA, "policy": self.policy,
                   "data": {"file": os.path.relpath(self.data, self.out), "sha256": _sha256(self.data),
                            "episodes_in_file": in_file},
                   "episodes": len(self._lines), "convention": self._convention}
        summary.update(self.extra)
        with open(os.path.join(self._staging, "summary.json"), "w", encoding="utf-8") as f:
            f.write(json.dumps(summary, indent=2, ensure_ascii=False) + "\n")
        if os.path.exists(self.out):
            shutil.rmtree(self.out)
        os.rename(self._staging, self.out)
        return self.out

    def __enter__(self):
        return self

    def __exit__(self, kind, value, tb):
        if kind is None:
            self.close()
        elif os.path.exists(self._staging):
            shutil.rmtree(self._staging)
        return False


def _is_python_eval(folder):
    try:
        with open(os.path.join(folder, "summary.json"), encoding="utf-8") as f:
            return json.load(f).get("schema") == SCHEMA
    except (OSError, ValueError, AttributeError):
        return False
