"""Model files in the safetensors layout, checked as agent/nn/safetensors.cpp checks them;
the dtypes NumPy lacks (BF16, float8) come as float32 copies."""

import json
import math
import struct

import numpy as np

from ._base import _Fields, _NotJson, _describe, _parse_json, _read_bytes, _refuse_constant
from .dataset import _check_vocab


def _float8_e4m3_table():
    # PyTorch's float8_e4m3fn: bias 7, no infinities, S.1111.111 is NaN.
    table = np.empty(256, np.float32)
    for b in range(256):
        sign = -1.0 if b & 0x80 else 1.0
        exponent, mantissa = (b >> 3) & 15, b & 7
        if exponent == 15 and mantissa == 7:
            table[b] = math.nan
        elif exponent == 0:
            table[b] = sign * mantissa * 2.0 ** -9
        else:
            table[b] = sign * (1 + mantissa / 8) * 2.0 ** (exponent - 7)
    return table


_F8_E4M3 = None


def _bf16(raw):
    return (raw.view("<u2").astype(np.uint32) << 16).view(np.float32)


def _f8_e5m2(raw):
    return (raw.astype(np.uint16) << 8).view(np.float16).astype(np.float32)


def _f8_e4m3(raw):
    global _F8_E4M3
    if _F8_E4M3 is None:
        _F8_E4M3 = _float8_e4m3_table()
    return _F8_E4M3[raw]


# safetensors dtype -> (bytes per element, NumPy dtype of the stored bytes, conversion or None)
_DTYPES = {
    "BOOL": (1, np.bool_, None), "U8": (1, np.uint8, None), "I8": (1, np.int8, None),
    "F8_E5M2": (1, np.uint8, _f8_e5m2), "F8_E4M3": (1, np.uint8, _f8_e4m3),
    "I16": (2, "<i2", None), "U16": (2, "<u2", None), "F16": (2, "<f2", None),
    "BF16": (2, "<u2", _bf16), "I32": (4, "<i4", None), "U32": (4, "<u4", None),
    "F32": (4, "<f4", None), "F64": (8, "<f8", None), "I64": (8, "<i8", None),
    "U64": (8, "<u8", None),
}
_MODEL_SCHEMAS = {"fsdvln.agent_model/1": "fsdvln.agent_config/1",
                  "fsdvln.baseline_model/1": "fsdvln.baseline_config/1"}
# Metadata entries that hold a JSON document rather than a plain string.
_JSON_METADATA = ("config", "normalization", "vocab", "provenance", "train_config")


def _shape_text(shape):
    return "[" + ", ".join(str(d) for d in shape) + "]"


def _is_count(value):
    return isinstance(value, int) and not isinstance(value, bool) and value >= 0


def _parse_header(text, label):
    duplicates = []

    def pairs(items):
        obj = dict(items)
        if len(obj) != len(items):
            seen = set()
            for key, _ in items:
                if key in seen:
                    duplicates.append(key)
                seen.add(key)
        return obj

    try:
        header = json.loads(text.decode("utf-8"), object_pairs_hook=pairs,
                            parse_constant=_refuse_constant)
    except UnicodeDecodeError as e:
        raise ValueError("%s: corrupt header at byte %d: invalid UTF-8" % (label, 8 + e.start)
                         ) from None
    except json.JSONDecodeError as e:
        # e.pos counts characters; the header's bytes start after the 8-byte length.
        byte = 8 + len(e.doc[:e.pos].encode("utf-8"))
        raise ValueError("%s: corrupt header at byte %d: %s" % (label, byte, e.msg)) from None
    except _NotJson as e:
        raise ValueError("%s: corrupt header: %s is not a JSON number" % (label, e.token)) from None
    except RecursionError:
        raise ValueError(label + ": corrupt header: nested too deeply") from None
    if duplicates:
        raise ValueError('%s: corrupt header: duplicate key "%s"' % (label, duplicates[0]))
    if not isinstance(header, dict):
        raise ValueError("%s: corrupt header: expected a JSON object, got %s" % (
            label, _describe(header)))
    return header


class Model:
    """A model file in the safetensors layout (agent and baseline models, training
    checkpoints, or any safetensors file).

    Attributes: `path`; `tensors` (dict name -> np.ndarray in file order: the dtype's NumPy
    twin, little-endian, shape as in the header; read-only views into the file's bytes, so use
    `.copy()` to change one; BF16, F8_E5M2 and F8_E4M3 have no NumPy dtype and come as float32
    copies); `dtypes` (dict name -> safetensors dtype, e.g. "F32"); `metadata` (the raw
    `__metadata__` string -> string map); `schema` (metadata "fsdvln", e.g.
    "fsdvln.agent_model/1"; None without it); `config`, `normalization`, `vocab`, `provenance`,
    `train_config` (the metadata entries that hold JSON, parsed; None when absent), also
    together in `parsed`; `parameter_count` (elements over every tensor); `header_bytes`
    (the header length N)."""

    def __init__(self, path):
        label, data = _read_bytes(path)
        self.path = label
        if len(data) < 8:
            raise ValueError("%s: truncated: %d bytes, shorter than the 8-byte header length" % (
                label, len(data)))
        (n,) = struct.unpack("<Q", data[:8])
        if n > len(data) - 8:
            raise ValueError("%s: truncated: the header is %d bytes but the file has %d after the"
                             " length" % (label, n, len(data) - 8))
        if n > 100 << 20:
            raise ValueError(label + ": corrupt: header longer than 100 MB")
        header = _parse_header(data[8:8 + n], label)
        self.header_bytes = n
        data_size = len(data) - 8 - n
        self.metadata = {}
        entries = []
        for name, entry in header.items():
            if name == "__metadata__":
                if not isinstance(entry, dict):
                    raise ValueError("%s: __metadata__ must be an object, got %s" % (
                        label, _describe(entry)))
                for key, value in entry.items():
                    if not isinstance(value, str):
                        raise ValueError('%s: __metadata__ "%s" must be a string, got %s' % (
                            label, key, _describe(value)))
                self.metadata = dict(entry)
                continue
            entries.append(self._check_entry(label, name, entry, len(data), data_size))
        entries.sort(key=lambda e: e[3])
        at = 0
        for name, _, _, begin, end in entries:
            if begin != at:
                raise ValueError('%s: corrupt: tensor "%s" does not start where the previous one'
                                 " ends (byte %d)" % (label, name, at))
            at = end
        if at != data_size:
            raise ValueError("%s: corrupt: the tensors cover %d bytes of a %d-byte data section"
                             % (label, at, data_size))
        self.tensors = {}
        self.dtypes = {}
        for name, dtype, shape, begin, end in entries:
            size, stored, convert = _DTYPES[dtype]
            array = np.frombuffer(data, stored, (end - begin) // size, 8 + n + begin)
            if convert is not None:
                array = convert(array)
            self.tensors[name] = array.reshape(shape)
            self.dtypes[name] = dtype
        self.schema = self.metadata.get("fsdvln")
        self.parsed = {}
        for key in _JSON_METADATA:
            if key not in self.metadata:
                continue
            try:
                self.parsed[key] = _parse_json(self.metadata[key],
                                               '%s (metadata "%s")' % (label, key))
            except ValueError:
                # Only our own files promise JSON there; another tool's "config" may be text.
                if self.schema is not None:
                    raise
        self._check_model_metadata(label)
        for key in _JSON_METADATA:
            setattr(self, key, self.parsed.get(key))

    @staticmethod
    def _check_entry(label, name, entry, file_size, data_size):
        where = '%s: tensor "%s": ' % (label, name)
        if not isinstance(entry, dict):
            raise ValueError(where + "expected an object, got " + _describe(entry))
        for key in entry:
            if key not in ("dtype", "shape", "data_offsets"):
                raise ValueError(where + 'unknown field "%s"' % key)
        dtype, shape, offsets = entry.get("dtype"), entry.get("shape"), entry.get("data_offsets")
        if not isinstance(dtype, str):
            raise ValueError(where + "expected a string dtype")
        if not isinstance(shape, list):
            raise ValueError(where + "expected a shape array")
        if not (isinstance(offsets, list) and len(offsets) == 2 and all(map(_is_count, offsets))):
            raise ValueError(where + "expected data_offsets [begin, end]")
        if dtype not in _DTYPES:
            raise ValueError(where + 'unknown dtype "%s"' % dtype)
        count = 1
        for i, d in enumerate(shape):
            if not _is_count(d):
                raise ValueError(where + "shape entries must be non-negative integers")
            count *= d
            if count > file_size:
                raise ValueError(where + "shape %s exceeds the file" % _shape_text(shape[:i + 1]))
        begin, end = offsets
        if begin > end or end - begin != count * _DTYPES[dtype][0]:
            raise ValueError(where + "data_offsets [%d, %d] do not hold shape %s of %s" % (
                begin, end, _shape_text(shape), dtype))
        if end > data_size:
            raise ValueError('%s: truncated: tensor "%s" ends at byte %d of a %d-byte data section'
                             % (label, name, end, data_size))
        return name, dtype, tuple(shape), begin, end

    def _check_model_metadata(self, label):
        config_schema = _MODEL_SCHEMAS.get(self.schema)
        if config_schema is None:
            return
        # What readModelMetadata (agent/model/model_file.cpp) requires of a model file.
        for key in ("config", "vocab", "normalization", "provenance"):
            if key not in self.metadata:
                raise ValueError('%s: __metadata__: expected a "%s" entry, got none' % (label, key))
        _Fields('%s (metadata "config")' % label, self.parsed["config"]).schema(config_schema)
        _check_vocab('%s (metadata "vocab")' % label, self.parsed["vocab"])
        _Fields('%s (metadata "normalization")' % label, self.parsed["normalization"])
        if not isinstance(self.parsed["provenance"], dict):
            raise ValueError('%s (metadata "provenance"): expected a JSON object' % label)

    @property
    def parameter_count(self):
        return sum(int(t.size) for t in self.tensors.values())

    def __repr__(self):
        return "<Model %s: %s, %d tensors, %d parameters>" % (
            self.path, self.schema, len(self.tensors), self.parameter_count)


def load_model(path):
    """A model file (safetensors layout, docs/formats.md "Model files"): a Model.

    Checked as agent/nn/safetensors.cpp checks it: the header length against the file, the
    header's JSON (keys once each), `__metadata__` strings, each tensor entry's fields, a known
    dtype, shape x dtype size == its byte length, offsets contiguous from 0 to the end of the
    data. An agent or baseline model (metadata "fsdvln") must also have its config (of the
    matching schema), vocab, normalization and provenance entries."""
    return Model(path)
