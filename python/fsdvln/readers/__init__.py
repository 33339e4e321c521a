"""Readers for the files fsdvln writes (docs/formats.md), into dicts, lists and NumPy arrays.

Standard library and NumPy only, so that they work where the compiled module is not built. They
read our files; they are not a second validator: each checks the schema, the required fields,
their types and whatever its arrays are made from, and keeps every other field as the file has
it. A malformed file raises ValueError with one line in the words of the C++ readers
(`FILE: /json/pointer: expected ..., got ...`; `FILE:LINE: ...` in a JSON-lines file;
`FILE:LINE:COL: ...` for text that is not JSON). A missing file raises FileNotFoundError (an
OSError) whose message is `FILE: cannot open: No such file or directory`. The manual:
docs/python.md.
"""

# The readers by file kind; _base holds what they share (file errors, JSON, field checks).
from ._base import Document, load_json, load_jsonl
from .dataset import Dataset, load_dataset, load_manifest, load_vocab
from .episodes import ACTION_NAMES, Episodes, load_episodes
from .model import Model, load_model
from .png import load_depth, load_frame, load_png
from .runs import (Evaluation, Run, load_evaluation, load_loss, load_metrics, load_run,
                   load_trajectory)
from .world import load_world

__all__ = [
    "ACTION_NAMES",
    "Document",
    "Episodes",
    "Model",
    "Run",
    "Evaluation",
    "Dataset",
    "load_json",
    "load_jsonl",
    "load_world",
    "load_episodes",
    "load_trajectory",
    "load_metrics",
    "load_vocab",
    "load_manifest",
    "load_dataset",
    "load_run",
    "load_evaluation",
    "load_loss",
    "load_model",
    "load_png",
    "load_frame",
    "load_depth",
]
