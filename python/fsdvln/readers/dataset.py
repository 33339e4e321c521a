"""Data set folders (`fsdvln dataset build`): the vocabulary, the manifest and its splits,
with episodes read per split when asked. Model files check their vocab entry here too."""

import os

import numpy as np

from ._base import (_ABSENT, _Fields, _document, _fail, _folder, _parse_json, _read_bytes,
                    _resolve)
from .episodes import load_episodes

_VOCAB_SPECIALS = ("<pad>", "<unk>", "<bos>", "<eos>", "<num>")


def _check_vocab(label, value):
    f = _Fields(label, value)
    f.schema("fsdvln.vocab/1")
    if f.get("config") is not _ABSENT:
        c = f.object("config", "an object {min_count, max_size}")
        c.optional_integer("min_count", 1, 1 << 30)
        c.optional_integer("max_size", 0, 1 << 30)
    tokens = f.require("tokens", "an array of token strings")
    if not isinstance(tokens, list) or len(tokens) < len(_VOCAB_SPECIALS):
        f.fail("tokens", "an array starting with the special tokens")
    index = {}
    for i, t in enumerate(tokens):
        pointer = "/tokens/%d" % i
        if not isinstance(t, str) or not t:
            _fail(label, pointer, "a non-empty string", t)
        if i < len(_VOCAB_SPECIALS) and t != _VOCAB_SPECIALS[i]:
            _fail(label, pointer, '"%s"' % _VOCAB_SPECIALS[i], t)
        if t in index:
            _fail(label, pointer, "a token that appears once", t)
        index[t] = i
    counts = [0] * len(tokens)
    if f.get("counts") is not _ABSENT:
        counts = f.value["counts"]
        if not isinstance(counts, list) or len(counts) != len(tokens):
            f.fail("counts", "an array as long as /tokens")
        for i, c in enumerate(counts):
            if not (isinstance(c, int) and not isinstance(c, bool) and c >= 0):
                _fail(label, "/counts/%d" % i, "a non-negative integer", c)
    vocab = _document(f.value, label)
    vocab.index = index
    vocab.counts = np.array(counts, np.int64)
    return vocab


def load_vocab(path):
    """A vocabulary, `fsdvln.vocab/1` (a data set's vocab.json).

    Returns a Document with attributes `index` (dict token -> id; ids are positions in
    "tokens", the five specials first) and `counts` ((V,) int64, zeros when absent). Checks the
    specials, that every token is a non-empty string appearing once, and the counts."""
    label, data = _read_bytes(path)
    return _check_vocab(label, _parse_json(data, label))


def load_manifest(path):
    """A data set's manifest.json, `fsdvln.manifest/1`.

    Returns a Document (the JSON object as it is) with attribute `splits`: dict split name ->
    {"path": the split file resolved against the manifest's folder, "episodes": int}. Checks
    the schema and each split's `file` and `episodes`; the rest is the build's record and is
    left as it is."""
    label, data = _read_bytes(path)
    f = _Fields(label, _parse_json(data, label))
    f.schema("fsdvln.manifest/1")
    splits = {}
    s = f.object("splits", "an object {train, val_seen, val_unseen}")
    for name in s.value:
        split = s.object(name, "an object {file, episodes, worlds}")
        splits[name] = {"path": _resolve(label, split.string("file")),
                        "episodes": split.integer("episodes", 0, 10 ** 9)}
    manifest = _document(f.value, label)
    manifest.splits = splits
    return manifest


class Dataset:
    """A data set folder (`fsdvln dataset build`): `path`, `manifest` (see load_manifest),
    `vocab` (see load_vocab; None without vocab.json), `splits` (dict split name -> split file
    path, from the manifest), `world_paths` (sorted paths of DIR/worlds/*.json). Episodes are
    read when asked: `episodes(split)` returns load_episodes of that split's file."""

    def __init__(self, path):
        self.path = _folder(path, "a data set")
        self.manifest = load_manifest(os.path.join(self.path, "manifest.json"))
        vocab = os.path.join(self.path, "vocab.json")
        self.vocab = load_vocab(vocab) if os.path.exists(vocab) else None
        self.splits = {name: s["path"] for name, s in self.manifest.splits.items()}
        worlds = os.path.join(self.path, "worlds")
        self.world_paths = sorted(os.path.join(worlds, n) for n in os.listdir(worlds)
                                  if n.endswith(".json")) if os.path.isdir(worlds) else []

    def episodes(self, split):
        if split not in self.splits:
            raise KeyError("%s: no split %r (the manifest names %s)" %
                           (self.path, split, ", ".join(self.splits)))
        return load_episodes(self.splits[split])

    def __repr__(self):
        return "<Dataset %s: %s>" % (self.path, ", ".join(
            "%s %d" % (n, s["episodes"]) for n, s in self.manifest.splits.items()))


def load_dataset(path):
    """A data set folder: a Dataset (manifest, vocabulary, split paths, episodes on demand)."""
    return Dataset(path)
