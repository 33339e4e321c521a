#include "agent/nn/safetensors.h"

#include <unistd.h>

#include <algorithm>
#include <cctype>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <set>
#include <sstream>

namespace fsd::nn {

namespace {

// ---------------------------------------------------------------- header JSON
// Only what a safetensors header holds: objects, strings, arrays and non-negative integers.

struct JValue {
  enum Kind { String, Integer, Array, Object } kind = String;
  std::string str;
  std::uint64_t integer = 0;
  std::vector<JValue> items;
  std::vector<std::pair<std::string, JValue>> members;
};

class HeaderParser {
 public:
  HeaderParser(const std::string& text, const std::string& file) : s_(text), file_(file) {}

  JValue parseDocument() {
    skipSpace();
    if (peek() != '{') fail("the header must be a JSON object");
    JValue v = parseValue(0);
    skipSpace();
    if (pos_ != s_.size()) fail("unexpected text after the header object");
    return v;
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw ModelFileError(file_ + ": corrupt header at byte " + std::to_string(pos_ + 8) + ": " + what);
  }
  char peek() const { return pos_ < s_.size() ? s_[pos_] : '\0'; }
  void skipSpace() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\n' || s_[pos_] == '\r' || s_[pos_] == '\t')) ++pos_;
  }
  void expect(char c) {
    skipSpace();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++pos_;
  }
  JValue parseValue(int depth) {
    if (depth > 4) fail("nesting too deep");
    skipSpace();
    const char c = peek();
    if (c == '{') return parseObject(depth);
    if (c == '[') return parseArray(depth);
    if (c == '"') {
      JValue v;
      v.str = parseString();
      return v;
    }
    if (c >= '0' && c <= '9') return parseInteger();
    fail("expected an object, array, string or non-negative integer");
  }
  JValue parseObject(int depth) {
    JValue v;
    v.kind = JValue::Object;
    expect('{');
    skipSpace();
    if (peek() == '}') {
      ++pos_;
      return v;
    }
    std::set<std::string> seen;
    for (;;) {
      skipSpace();
      if (peek() != '"') fail("expected a key string");
      std::string key = parseString();
      if (!seen.insert(key).second) fail("duplicate key \"" + key + "\"");
      expect(':');
      v.members.emplace_back(std::move(key), parseValue(depth + 1));
      skipSpace();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      expect('}');
      return v;
    }
  }
  JValue parseArray(int depth) {
    JValue v;
    v.kind = JValue::Array;
    expect('[');
    skipSpace();
    if (peek() == ']') {
      ++pos_;
      return v;
    }
    for (;;) {
      v.items.push_back(parseValue(depth + 1));
      skipSpace();
      if (peek() == ',') {
        ++pos_;
        continue;
      }
      expect(']');
      return v;
    }
  }
  JValue parseInteger() {
    JValue v;
    v.kind = JValue::Integer;
    if (peek() == '0' && pos_ + 1 < s_.size() && std::isdigit((unsigned char)s_[pos_ + 1]))
      fail("leading zero in a number");
    while (std::isdigit((unsigned char)peek())) {
      if (v.integer > (std::uint64_t(1) << 53)) fail("number too large");
      v.integer = v.integer * 10 + std::uint64_t(peek() - '0');
      ++pos_;
    }
    if (peek() == '.' || peek() == 'e' || peek() == 'E') fail("expected an integer");
    return v;
  }
  unsigned hex4() {
    if (pos_ + 4 > s_.size()) fail("truncated \\u escape");
    unsigned u = 0;
    for (int i = 0; i < 4; ++i) {
      const char c = s_[pos_++];
      u <<= 4;
      if (c >= '0' && c <= '9') u |= unsigned(c - '0');
      else if (c >= 'a' && c <= 'f') u |= unsigned(c - 'a' + 10);
      else if (c >= 'A' && c <= 'F') u |= unsigned(c - 'A' + 10);
      else fail("bad \\u escape");
    }
    return u;
  }
  static void appendUtf8(std::string& out, unsigned cp) {
    if (cp < 0x80) out += char(cp);
    else if (cp < 0x800) {
      out += char(0xC0 | (cp >> 6));
      out += char(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
      out += char(0xE0 | (cp >> 12));
      out += char(0x80 | ((cp >> 6) & 0x3F));
      out += char(0x80 | (cp & 0x3F));
    } else {
      out += char(0xF0 | (cp >> 18));
      out += char(0x80 | ((cp >> 12) & 0x3F));
      out += char(0x80 | ((cp >> 6) & 0x3F));
      out += char(0x80 | (cp & 0x3F));
    }
  }
  std::string parseString() {
    ++pos_;  // opening quote
    std::string out;
    for (;;) {
      if (pos_ >= s_.size()) fail("unterminated string");
      const char c = s_[pos_++];
      if (c == '"') return out;
      if ((unsigned char)c < 0x20) fail("control character in a string");
      if (c != '\\') {
        out += c;
        continue;
      }
      if (pos_ >= s_.size()) fail("unterminated string");
      const char e = s_[pos_++];
      switch (e) {
        case '"': out += '"'; break;
        case '\\': out += '\\'; break;
        case '/': out += '/'; break;
        case 'b': out += '\b'; break;
        case 'f': out += '\f'; break;
        case 'n': out += '\n'; break;
        case 'r': out += '\r'; break;
        case 't': out += '\t'; break;
        case 'u': {
          unsigned cp = hex4();
          if (cp >= 0xD800 && cp < 0xDC00) {
            if (pos_ + 2 > s_.size() || s_[pos_] != '\\' || s_[pos_ + 1] != 'u') fail("lone surrogate");
            pos_ += 2;
            const unsigned lo = hex4();
            if (lo < 0xDC00 || lo >= 0xE000) fail("lone surrogate");
            cp = 0x10000 + ((cp - 0xD800) << 10) + (lo - 0xDC00);
          } else if (cp >= 0xDC00 && cp < 0xE000) {
            fail("lone surrogate");
          }
          appendUtf8(out, cp);
          break;
        }
        default: fail("bad escape");
      }
    }
  }

  const std::string& s_;
  const std::string& file_;
  std::size_t pos_ = 0;
};

// serde_json's escaping: quote, backslash and control characters; UTF-8 passes through.
void appendJsonString(std::string& out, const std::string& s) {
  out += '"';
  for (const char ch : s) {
    const unsigned char c = (unsigned char)ch;
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\b': out += "\\b"; break;
      case '\f': out += "\\f"; break;
      case '\n': out += "\\n"; break;
      case '\r': out += "\\r"; break;
      case '\t': out += "\\t"; break;
      default:
        if (c < 0x20) {
          char buf[8];
          std::snprintf(buf, sizeof buf, "\\u%04x", c);
          out += buf;
        } else {
          out += ch;
        }
    }
  }
  out += '"';
}

// The reference writer's dtype order (its Dtype enum); files sort wider-ranked dtypes first.
int dtypeRank(const std::string& d) {
  static const char* order[] = {"BOOL", "U8",  "I8",  "F8_E5M2", "F8_E4M3", "I16", "U16", "F16",
                                "BF16", "I32", "U32", "F32",     "F64",     "I64", "U64"};
  for (int i = 0; i < int(sizeof order / sizeof order[0]); ++i)
    if (d == order[i]) return i;
  return -1;
}

std::string shapeText(const std::vector<std::int64_t>& shape) {
  std::string s = "[";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

bool littleEndianHost() {
  const std::uint16_t one = 1;
  unsigned char b;
  std::memcpy(&b, &one, 1);
  return b == 1;
}

}  // namespace

int dtypeSize(const std::string& d) {
  if (d == "BOOL" || d == "U8" || d == "I8" || d == "F8_E5M2" || d == "F8_E4M3") return 1;
  if (d == "I16" || d == "U16" || d == "F16" || d == "BF16") return 2;
  if (d == "I32" || d == "U32" || d == "F32") return 4;
  if (d == "F64" || d == "I64" || d == "U64") return 8;
  return 0;
}

std::string encodeSafetensors(const SafetensorsData& data) {
  std::vector<const TensorRecord*> order;
  for (const auto& t : data.tensors) {
    const int size = dtypeSize(t.dtype);
    if (size == 0) throw ModelFileError("tensor " + t.name + ": unknown dtype " + t.dtype);
    std::int64_t n = 1;
    for (auto d : t.shape) n *= d;
    if (std::int64_t(t.bytes.size()) != n * size)
      throw ModelFileError("tensor " + t.name + ": " + std::to_string(t.bytes.size()) +
                           " bytes for shape " + shapeText(t.shape));
    order.push_back(&t);
  }
  std::stable_sort(order.begin(), order.end(), [](const TensorRecord* a, const TensorRecord* b) {
    const int ra = dtypeRank(a->dtype), rb = dtypeRank(b->dtype);
    return ra != rb ? ra > rb : a->name < b->name;
  });
  std::string header = "{";
  bool first = true;
  if (!data.metadata.empty()) {
    header += "\"__metadata__\":{";
    bool firstKey = true;
    for (const auto& [k, v] : data.metadata) {
      if (!firstKey) header += ',';
      firstKey = false;
      appendJsonString(header, k);
      header += ':';
      appendJsonString(header, v);
    }
    header += '}';
    first = false;
  }
  std::uint64_t offset = 0;
  for (const TensorRecord* t : order) {
    if (!first) header += ',';
    first = false;
    appendJsonString(header, t->name);
    header += ":{\"dtype\":";
    appendJsonString(header, t->dtype);
    header += ",\"shape\":[";
    for (std::size_t i = 0; i < t->shape.size(); ++i) header += (i ? "," : "") + std::to_string(t->shape[i]);
    header += "],\"data_offsets\":[" + std::to_string(offset) + ",";
    offset += t->bytes.size();
    header += std::to_string(offset) + "]}";
  }
  header += '}';
  header.append((8 - header.size() % 8) % 8, ' ');
  std::string out(8, '\0');
  const std::uint64_t n = header.size();
  for (int i = 0; i < 8; ++i) out[std::size_t(i)] = char((n >> (8 * i)) & 0xFF);
  out += header;
  for (const TensorRecord* t : order) out += t->bytes;
  return out;
}

SafetensorsData decodeSafetensors(const std::string& bytes, const std::string& file) {
  if (bytes.size() < 8)
    throw ModelFileError(file + ": truncated: " + std::to_string(bytes.size()) +
                         " bytes, shorter than the 8-byte header length");
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | (unsigned char)bytes[std::size_t(i)];
  if (n > bytes.size() - 8)
    throw ModelFileError(file + ": truncated: the header is " + std::to_string(n) + " bytes but the file has " +
                         std::to_string(bytes.size() - 8) + " after the length");
  if (n > (std::uint64_t(100) << 20)) throw ModelFileError(file + ": corrupt: header longer than 100 MB");
  const JValue doc = HeaderParser(bytes.substr(8, n), file).parseDocument();
  SafetensorsData data;
  struct Span {
    std::uint64_t begin, end;
    std::size_t index;
  };
  std::vector<Span> spans;
  const std::uint64_t dataSize = bytes.size() - 8 - n;
  for (const auto& [name, v] : doc.members) {
    const std::string where = file + ": tensor \"" + name + "\": ";
    if (name == "__metadata__") {
      if (v.kind != JValue::Object) throw ModelFileError(file + ": __metadata__ must be an object");
      for (const auto& [k, s] : v.members) {
        if (s.kind != JValue::String)
          throw ModelFileError(file + ": __metadata__ \"" + k + "\" must be a string");
        data.metadata[k] = s.str;
      }
      continue;
    }
    if (v.kind != JValue::Object) throw ModelFileError(where + "expected an object");
    TensorRecord t;
    t.name = name;
    const JValue *dtype = nullptr, *shape = nullptr, *offsets = nullptr;
    for (const auto& [k, f] : v.members) {
      if (k == "dtype") dtype = &f;
      else if (k == "shape") shape = &f;
      else if (k == "data_offsets") offsets = &f;
      else throw ModelFileError(where + "unknown field \"" + k + "\"");
    }
    if (!dtype || dtype->kind != JValue::String) throw ModelFileError(where + "expected a string dtype");
    if (!shape || shape->kind != JValue::Array) throw ModelFileError(where + "expected a shape array");
    if (!offsets || offsets->kind != JValue::Array || offsets->items.size() != 2 ||
        offsets->items[0].kind != JValue::Integer || offsets->items[1].kind != JValue::Integer)
      throw ModelFileError(where + "expected data_offsets [begin, end]");
    t.dtype = dtype->str;
    const int size = dtypeSize(t.dtype);
    if (size == 0) throw ModelFileError(where + "unknown dtype \"" + t.dtype + "\"");
    std::uint64_t count = 1;
    for (const auto& d : shape->items) {
      if (d.kind != JValue::Integer) throw ModelFileError(where + "shape entries must be integers");
      t.shape.push_back(std::int64_t(d.integer));
      if (d.integer != 0 && count > bytes.size() / d.integer)  // checked before it can overflow
        throw ModelFileError(where + "shape " + shapeText(t.shape) + " exceeds the file");
      count *= d.integer;
    }
    const std::uint64_t b = offsets->items[0].integer, e = offsets->items[1].integer;
    if (b > e || e - b != count * std::uint64_t(size))
      throw ModelFileError(where + "data_offsets [" + std::to_string(b) + ", " + std::to_string(e) +
                           "] do not hold shape " + shapeText(t.shape) + " of " + t.dtype);
    if (e > dataSize)
      throw ModelFileError(file + ": truncated: tensor \"" + name + "\" ends at byte " + std::to_string(e) +
                           " of a " + std::to_string(dataSize) + "-byte data section");
    spans.push_back({b, e, data.tensors.size()});
    data.tensors.push_back(std::move(t));
  }
  std::sort(spans.begin(), spans.end(), [](const Span& a, const Span& b) { return a.begin < b.begin; });
  std::uint64_t at = 0;
  for (const Span& s : spans) {
    if (s.begin != at)
      throw ModelFileError(file + ": corrupt: tensor \"" + data.tensors[s.index].name +
                           "\" does not start where the previous one ends (byte " + std::to_string(at) + ")");
    data.tensors[s.index].bytes = bytes.substr(8 + n + s.begin, s.end - s.begin);
    at = s.end;
  }
  if (at != dataSize)
    throw ModelFileError(file + ": corrupt: the tensors cover " + std::to_string(at) + " bytes of a " +
                         std::to_string(dataSize) + "-byte data section");
  std::vector<TensorRecord> ordered;
  for (const Span& s : spans) ordered.push_back(std::move(data.tensors[s.index]));
  data.tensors = std::move(ordered);
  return data;
}

SafetensorsData readSafetensors(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ModelFileError(path + ": cannot open the model file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return decodeSafetensors(ss.str(), path);
}

void writeFileAtomically(const std::string& path, const std::string& bytes) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw ModelFileError(path + ": cannot write (cannot create " + tmp + ")");
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const bool flushed = std::fflush(f) == 0 && ::fsync(fileno(f)) == 0;
  const bool closed = std::fclose(f) == 0;
  if (!written || !flushed || !closed || std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw ModelFileError(path + ": cannot write the file");
  }
}

void writeSafetensors(const std::string& path, const SafetensorsData& data) {
  writeFileAtomically(path, encodeSafetensors(data));
}

void saveModel(const std::string& path, const ParamList<float>& params,
               const std::map<std::string, std::string>& metadata) {
  if (!littleEndianHost()) throw ModelFileError(path + ": model files need a little-endian host");
  SafetensorsData data;
  data.metadata = metadata;
  data.metadata.emplace("format", "pt");  // what PyTorch-side loaders (transformers) look for
  std::set<std::string> names;
  for (const auto& p : params) {
    if (!names.insert(p.name).second) throw ModelFileError(path + ": two parameters named " + p.name);
    TensorRecord t;
    t.name = p.name;
    t.dtype = "F32";
    t.shape = p.param->shape;
    t.bytes.assign(reinterpret_cast<const char*>(p.param->value.data()),
                   std::size_t(p.param->value.size()) * sizeof(float));
    data.tensors.push_back(std::move(t));
  }
  writeSafetensors(path, data);
}

std::map<std::string, std::string> loadModel(const std::string& path, const ParamList<float>& params) {
  if (!littleEndianHost()) throw ModelFileError(path + ": model files need a little-endian host");
  const SafetensorsData data = readSafetensors(path);
  std::map<std::string, const TensorRecord*> byName;
  for (const auto& t : data.tensors) byName[t.name] = &t;
  std::set<std::string> wanted;
  for (const auto& p : params) {
    wanted.insert(p.name);
    const auto it = byName.find(p.name);
    if (it == byName.end()) throw ModelFileError(path + ": missing tensor \"" + p.name + "\"");
    const TensorRecord& t = *it->second;
    if (t.dtype != "F32")
      throw ModelFileError(path + ": tensor \"" + p.name + "\" is " + t.dtype + ", expected F32");
    if (t.shape != p.param->shape)
      throw ModelFileError(path + ": tensor \"" + p.name + "\" has shape " + shapeText(t.shape) +
                           ", the model expects " + shapeText(p.param->shape));
  }
  for (const auto& t : data.tensors)
    if (!wanted.count(t.name))
      throw ModelFileError(path + ": unexpected tensor \"" + t.name + "\" (not in the model)");
  for (const auto& p : params) {
    const TensorRecord& t = *byName[p.name];
    std::memcpy(p.param->value.data(), t.bytes.data(), t.bytes.size());
  }
  return data.metadata;
}

}  // namespace fsd::nn
