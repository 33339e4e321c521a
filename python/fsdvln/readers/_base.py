"""What every reader shares: files and their one-line errors, JSON text with FILE:LINE:COL,
the JSON-pointer field checks in the C++ ObjectReader's words, and Document. The generic
load_json and load_jsonl live here too, as they need nothing else."""

import errno
import json
import math
import os
import stat

_ABSENT = object()


# --- files and their errors ------------------------------------------------------------------

class _OneLine:
    """Keeps errno and filename for callers while the message is the C++ one-line error."""

    def __str__(self):
        return self.line


class _FileNotFound(_OneLine, FileNotFoundError):
    pass


class _IsADirectory(_OneLine, IsADirectoryError):
    pass


class _NotADirectory(_OneLine, NotADirectoryError):
    pass


class _PermissionDenied(_OneLine, PermissionError):
    pass


class _OtherOSError(_OneLine, OSError):
    pass


_OS_ERROR_CLASSES = {errno.ENOENT: _FileNotFound, errno.EISDIR: _IsADirectory,
                     errno.ENOTDIR: _NotADirectory, errno.EACCES: _PermissionDenied}


def _os_error(code, label, line):
    error = _OS_ERROR_CLASSES.get(code, _OtherOSError)(code, os.strerror(code), label)
    error.line = line
    return error


def _stat(label):
    try:
        return os.stat(label)
    except OSError as e:
        raise _os_error(e.errno, label, label + ": cannot open: " + os.strerror(e.errno)) from None


def _file_kind(mode):
    if stat.S_ISDIR(mode):
        return "a directory"
    if stat.S_ISFIFO(mode):
        return "a pipe"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "not a regular file"


def _read_bytes(path):
    label = os.fspath(path)
    st = _stat(label)
    if stat.S_ISDIR(st.st_mode):
        raise _os_error(errno.EISDIR, label, label + ": expected a file, got a directory")
    # Only regular files: a pipe with no writer never opens, /dev/zero never ends.
    if not stat.S_ISREG(st.st_mode):
        raise ValueError(label + ": expected a file, got " + _file_kind(st.st_mode))
    try:
        with open(label, "rb") as f:
            return label, f.read()
    except OSError as e:
        raise _os_error(e.errno, label, label + ": cannot open: " + os.strerror(e.errno)) from None


def _folder(path, what):
    label = os.fspath(path)
    if not stat.S_ISDIR(_stat(label).st_mode):
        raise _os_error(errno.ENOTDIR, label, label + ": expected a folder (" + what +
                        "), got a file")
    return label


def _resolve(base_file, relative):
    """A path named inside a file, relative to that file (absolute paths as they are)."""
    if os.path.isabs(relative):
        return relative
    return os.path.join(os.path.dirname(base_file), relative)


# --- JSON text -------------------------------------------------------------------------------

class _NotJson(Exception):
    def __init__(self, token, message):
        super().__init__(message)
        self.token = token
        self.message = message


def _refuse_constant(token):
    # Python reads NaN and Infinity; JSON and the C++ readers do not.
    raise _NotJson(token, "expected valid JSON, got " + token + " (not a JSON number)")


def _finite_float(token):
    value = float(token)
    if math.isinf(value):
        raise _NotJson(token, "expected a finite number, got %s (too large to represent)" % token)
    return value


def _bounded_int(token):
    # Past ~300 digits the C++ reader overflows a double; Python would refuse 4300 digits with
    # its own words.
    if len(token) > 300:
        raise _NotJson(token, "expected a finite number, got " + token[:40] +
                       "... (too large to represent)")
    return int(token)


def _line_col(text, offset):
    line = text.count("\n", 0, offset) + 1
    return "%d:%d" % (line, offset - (text.rfind("\n", 0, offset) + 1) + 1)


def _find_pointer(value, target_id, pointer=""):
    if id(value) == target_id:
        return pointer
    children = value.items() if isinstance(value, dict) else (
        enumerate(value) if isinstance(value, list) else ())
    for key, child in children:
        if isinstance(child, (dict, list)):
            found = _find_pointer(child, target_id, _child(pointer, key))
            if found is not None:
                return found
    return None


def _parse_json(data, label):
    """Bytes or text of one JSON document; label:LINE:COL for what is not JSON."""
    if isinstance(data, bytes):
        try:
            text = data.decode("utf-8")
        except UnicodeDecodeError as e:
            prefix = data[:e.start].decode("utf-8", "replace")
            raise ValueError(label + ":" + _line_col(prefix, len(prefix)) +
                             ": expected valid JSON, got invalid UTF-8") from None
    else:
        text = data
    if text.startswith("\ufeff"):
        text = text[1:]
    duplicates = []

    def pairs(items):
        obj = dict(items)
        if len(obj) != len(items):
            seen = set()
            for key, _ in items:
                if key in seen:
                    duplicates.append((obj, key))
                    break
                seen.add(key)
        return obj

    try:
        value = json.loads(text, object_pairs_hook=pairs, parse_float=_finite_float,
                           parse_int=_bounded_int, parse_constant=_refuse_constant)
    except json.JSONDecodeError as e:
        if not text.strip(" \t\r\n"):
            what = "the file is empty"
        else:
            what = "a syntax error (" + e.msg[:1].lower() + e.msg[1:] + ")"
        raise ValueError("%s:%d:%d: expected valid JSON, got %s" % (label, e.lineno, e.colno, what)
                         ) from None
    except _NotJson as e:
        at = max(text.find(e.token), 0)
        raise ValueError(label + ":" + _line_col(text, at) + ": " + e.message) from None
    except RecursionError:
        raise ValueError(label + ": expected at most 64 levels of nesting, got more") from None
    if duplicates:
        obj, key = duplicates[0]
        where = _find_pointer(value, id(obj))
        pointer = _child(where, key) if where is not None else "/"
        raise ValueError('%s: %s: expected each key once, got a second "%s"'
                         % (label, pointer, key))
    return value


def _jsonl_values(data, label):
    """(line number, value) per non-blank line of a JSON-lines file."""
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        line = data.count(b"\n", 0, e.start) + 1
        raise ValueError("%s:%d: expected valid JSON, got invalid UTF-8" % (label, line)) from None
    out = []
    for number, content in enumerate(text.split("\n"), start=1):
        if not content.strip(" \t\r"):
            continue
        try:
            value = _parse_json(content, label)
        except ValueError as e:
            # The parser counted within the one line it saw; name the file's line.
            message = str(e)
            prefix = label + ":1:"
            if message.startswith(prefix):
                message = "%s:%d:%s" % (label, number, message[len(prefix):])
            elif message.startswith(label + ": "):
                message = "%s:%d: %s" % (label, number, message[len(label) + 2:])
            raise ValueError(message) from None
        out.append((number, value))
    return out


# --- fields ----------------------------------------------------------------------------------

def _child(pointer, key):
    if isinstance(key, int):
        return "%s/%d" % (pointer, key)
    return pointer + "/" + key.replace("~", "~0").replace("/", "~1")


def _describe(value):
    """What a message says was found, as the C++ json::describe says it."""
    if isinstance(value, dict):
        return "an object"
    if isinstance(value, list):
        return "an array of %d item%s" % (len(value), "" if len(value) == 1 else "s")
    text = json.dumps(value, ensure_ascii=False, separators=(",", ":"))
    return text if len(text) <= 60 else text[:57] + "..."


def _fail(source, pointer, expected, value):
    raise ValueError("%s: %s: expected %s, got %s" % (source, pointer or "/", expected,
                                                     _describe(value)))


def _is_number(value):
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _finite(source, pointer, value, expected="a number"):
    if not _is_number(value):
        _fail(source, pointer, expected, value)
    try:
        number = float(value)
    except OverflowError:
        number = math.inf
    if not math.isfinite(number):
        _fail(source, pointer, "a finite number", value)
    return number


def _integer(source, pointer, value, low, high):
    expected = "an integer from %d to %d" % (low, high)
    if isinstance(value, int) and not isinstance(value, bool):
        if low <= value <= high:
            return value
    elif isinstance(value, float) and value.is_integer() and low <= value <= high:
        return int(value)  # JSON does not tell 3.0 from 3
    _fail(source, pointer, expected, value)


def _numbers(source, pointer, value, count):
    expected = "an array of %d numbers" % count
    if not isinstance(value, list) or len(value) != count:
        _fail(source, pointer, expected, value)
    return [_finite(source, _child(pointer, i), v) for i, v in enumerate(value)]


class _Fields:
    """One JSON object's fields, read with the messages of the C++ ObjectReader."""

    def __init__(self, source, value, pointer=""):
        if not isinstance(value, dict):
            _fail(source, pointer, "an object", value)
        self.source = source
        self.value = value
        self.pointer = pointer

    def at(self, key):
        return _child(self.pointer, key)

    def get(self, key):
        return self.value.get(key, _ABSENT)

    def require(self, key, expected):
        if key not in self.value:
            raise ValueError("%s: %s: expected %s, got nothing (the field is missing)" %
                             (self.source, self.at(key), expected))
        return self.value[key]

    def fail(self, key, expected):
        _fail(self.source, self.at(key), expected, self.value[key])

    def number(self, key):
        return _finite(self.source, self.at(key), self.require(key, "a number"))

    def optional_number(self, key, default=None):
        v = self.get(key)
        return default if v is _ABSENT else _finite(self.source, self.at(key), v)

    def nullable_number(self, key):
        """Required, a number or null (None)."""
        v = self.require(key, "a number or null")
        return None if v is None else _finite(self.source, self.at(key), v, "a number or null")

    def positive(self, key):
        v = _finite(self.source, self.at(key), self.require(key, "a positive number"),
                    "a positive number")
        if not v > 0:
            self.fail(key, "a positive number")
        return v

    def integer(self, key, low, high):
        return _integer(self.source, self.at(key), self.require(key, "an integer"), low, high)

    def optional_integer(self, key, low, high, default=None):
        v = self.get(key)
        return default if v is _ABSENT else _integer(self.source, self.at(key), v, low, high)

    def boolean(self, key):
        v = self.require(key, "true or false")
        if not isinstance(v, bool):
            self.fail(key, "true or false")
        return v

    def string(self, key):
        """Required and non-empty, as the C++ readers want required strings."""
        v = self.require(key, "a non-empty string")
        if not isinstance(v, str) or not v:
            self.fail(key, "a non-empty string")
        return v

    def optional_string(self, key, default=None):
        v = self.get(key)
        if v is _ABSENT:
            return default
        if not isinstance(v, str):
            self.fail(key, "a string")
        return v

    def text(self, key):
        """Required, a string that may be empty."""
        v = self.require(key, "a string")
        if not isinstance(v, str):
            self.fail(key, "a string")
        return v

    def nullable_string(self, key):
        """Required, a string or null (None)."""
        v = self.require(key, "a string or null")
        if v is not None and not isinstance(v, str):
            self.fail(key, "a string or null")
        return v

    def word(self, key, words, extra=""):
        expected = "one of " + ", ".join(words) + extra
        v = self.require(key, expected)
        if v not in words:
            self.fail(key, expected)
        return v

    def optional_word(self, key, words, extra="", aliases=None):
        v = self.get(key)
        if v is _ABSENT:
            return None
        if isinstance(v, str) and aliases and v in aliases:
            return aliases[v]
        if not isinstance(v, str) or v not in words:
            self.fail(key, "one of " + ", ".join(words) + extra)
        return v

    def numbers(self, key, count):
        return _numbers(self.source, self.at(key),
                        self.require(key, "an array of %d numbers" % count), count)

    def optional_numbers(self, key, count):
        v = self.get(key)
        return None if v is _ABSENT else _numbers(self.source, self.at(key), v, count)

    def strings(self, key):
        """Optional array of non-empty strings; [] when absent."""
        v = self.get(key)
        if v is _ABSENT:
            return []
        if not isinstance(v, list):
            self.fail(key, "an array of strings")
        for i, s in enumerate(v):
            if not isinstance(s, str) or not s:
                _fail(self.source, _child(self.at(key), i), "a non-empty string", s)
        return v

    def object(self, key, expected):
        return _Fields(self.source, self.require(key, expected), self.at(key))

    def array(self, key, expected):
        v = self.require(key, expected)
        if not isinstance(v, list):
            self.fail(key, expected)
        return v

    def schema(self, schema):
        v = self.require("schema", '"%s"' % schema)
        if v != schema:
            self.fail("schema", '"%s"' % schema)


class Document(dict):
    """A JSON object exactly as the file holds it (every field, unknown ones included), with
    the NumPy arrays a reader derives from it as attributes. `path` is the file it came from."""

    path = None


def _document(value, label):
    doc = Document(value)
    doc.path = label
    return doc


def load_json(path, schema=None):
    """Any JSON file fsdvln writes (summary.json of a safety campaign, table or latency
    folders, bench output, a train config, ...).

    Returns a Document (a dict) when the top level is an object, else the value itself. With
    `schema`, the top level must be an object whose "schema" field is that string. Raises
    ValueError for text that is not JSON (FILE:LINE:COL) or another schema."""
    label, data = _read_bytes(path)
    value = _parse_json(data, label)
    if schema is not None:
        _Fields(label, value).schema(schema)
    return _document(value, label) if isinstance(value, dict) else value


def load_jsonl(path):
    """A JSON-lines file (timing.jsonl, events.jsonl, ...): a list of its values, one per
    non-blank line, objects as dicts. Errors name FILE:LINE:COL."""
    label, data = _read_bytes(path)
    return [value for _, value in _jsonl_values(data, label)]


def _jsonl_objects(path, schema=None):
    label, data = _read_bytes(path)
    out = []
    for number, value in _jsonl_values(data, label):
        source = "%s:%d" % (label, number)
        fields = _Fields(source, value)
        if schema is not None:
            fields.schema(schema)
        out.append((source, number, fields))
    return label, out
