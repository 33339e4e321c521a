#include "agent/nn/safetensors.h"

#include <algorithm>
#include <cstring>
#include <set>

#include "core/files.h"
#include "core/json_reader.h"

namespace fsd::nn {

namespace {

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
    if (size == 0) throw Error("tensor " + t.name + ": unknown dtype " + t.dtype);
    std::int64_t n = 1;
    for (auto d : t.shape) n *= d;
    if (std::int64_t(t.bytes.size()) != n * size)
      throw Error("tensor " + t.name + ": " + std::to_string(t.bytes.size()) + " bytes for shape " +
                  shapeText(t.shape));
    order.push_back(&t);
  }
  std::stable_sort(order.begin(), order.end(), [](const TensorRecord* a, const TensorRecord* b) {
    const int ra = dtypeRank(a->dtype), rb = dtypeRank(b->dtype);
    return ra != rb ? ra > rb : a->name < b->name;
  });
  // Insertion order is the file's order; compact dump() writes no spaces and escapes exactly as
  // serde_json does (quote, backslash, control characters; UTF-8 as it is).
  json::Json header = json::Json::object();
  if (!data.metadata.empty()) {
    json::Json metadata = json::Json::object();
    for (const auto& [k, v] : data.metadata) metadata[k] = v;
    header["__metadata__"] = std::move(metadata);
  }
  std::uint64_t offset = 0;
  for (const TensorRecord* t : order) {
    // A repeated name would silently merge two entries of the header.
    if (header.contains(t->name)) throw Error("tensor " + t->name + ": named twice");
    const std::uint64_t begin = offset;
    offset += t->bytes.size();
    header[t->name] = {{"dtype", t->dtype}, {"shape", t->shape}, {"data_offsets", {begin, offset}}};
  }
  std::string text;
  try {
    text = header.dump();
  } catch (const json::Json::type_error& e) {
    throw Error(std::string("model file header: a name or metadata value is not valid UTF-8 (") +
                e.what() + ")");
  }
  text.append((8 - text.size() % 8) % 8, ' ');
  std::string out(8, '\0');
  const std::uint64_t n = text.size();
  for (int i = 0; i < 8; ++i) out[std::size_t(i)] = char((n >> (8 * i)) & 0xFF);
  out += text;
  for (const TensorRecord* t : order) out += t->bytes;
  return out;
}

namespace {

// The header as JSON. Keys must be unique at every level (a repeated tensor name would hide one
// of the two); the parser would keep the last, so the callback refuses them as they are read.
json::Json parseHeader(const std::string& text, const std::string& file) {
  std::vector<std::set<std::string>> keys;
  const auto unique = [&](int, json::Json::parse_event_t event, json::Json& parsed) {
    using E = json::Json::parse_event_t;
    if (event == E::object_start) keys.emplace_back();
    if (event == E::object_end && !keys.empty()) keys.pop_back();
    if (event == E::key && !keys.empty() && !keys.back().insert(parsed.get<std::string>()).second)
      throw Error(file + ": corrupt header: duplicate key \"" + parsed.get<std::string>() + "\"");
    return true;
  };
  try {
    json::Json doc = json::Json::parse(text, unique);
    if (!doc.is_object())
      throw Error(file + ": corrupt header: expected a JSON object, got " + json::describe(doc));
    return doc;
  } catch (const json::Json::parse_error& e) {
    // e.byte counts from 1 within the header, which starts after the 8-byte length.
    std::string what = e.what();
    const auto colon = what.find(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    throw Error(file + ": corrupt header at byte " +
                std::to_string(8 + std::max<std::size_t>(e.byte, 1) - 1) + ": " + what);
  } catch (const json::Json::exception& e) {
    throw Error(file + ": corrupt header: " + e.what());
  }
}

bool isCount(const json::Json& v) {
  return v.is_number_unsigned();
}

}  // namespace

SafetensorsData decodeSafetensors(const std::string& bytes, const std::string& file) {
  if (bytes.size() < 8)
    throw Error(file + ": truncated: " + std::to_string(bytes.size()) +
                " bytes, shorter than the 8-byte header length");
  std::uint64_t n = 0;
  for (int i = 7; i >= 0; --i) n = (n << 8) | (unsigned char)bytes[std::size_t(i)];
  if (n > bytes.size() - 8)
    throw Error(file + ": truncated: the header is " + std::to_string(n) +
                " bytes but the file has " + std::to_string(bytes.size() - 8) +
                " after the length");
  if (n > (std::uint64_t(100) << 20)) throw Error(file + ": corrupt: header longer than 100 MB");
  const json::Json doc = parseHeader(bytes.substr(8, n), file);
  SafetensorsData data;
  struct Span {
    std::uint64_t begin, end;
    std::size_t index;
  };
  std::vector<Span> spans;
  const std::uint64_t dataSize = bytes.size() - 8 - n;
  for (const auto& [name, v] : doc.items()) {
    const std::string where = file + ": tensor \"" + name + "\": ";
    if (name == "__metadata__") {
      if (!v.is_object())
        throw Error(file + ": __metadata__ must be an object, got " + json::describe(v));
      for (const auto& [k, s] : v.items()) {
        if (!s.is_string())
          throw Error(file + ": __metadata__ \"" + k + "\" must be a string, got " +
                      json::describe(s));
        data.metadata[k] = s.get<std::string>();
      }
      continue;
    }
    if (!v.is_object()) throw Error(where + "expected an object, got " + json::describe(v));
    TensorRecord t;
    t.name = name;
    const json::Json *dtype = nullptr, *shape = nullptr, *offsets = nullptr;
    for (const auto& [k, f] : v.items()) {
      if (k == "dtype")
        dtype = &f;
      else if (k == "shape")
        shape = &f;
      else if (k == "data_offsets")
        offsets = &f;
      else
        throw Error(where + "unknown field \"" + k + "\"");
    }
    if (!dtype || !dtype->is_string()) throw Error(where + "expected a string dtype");
    if (!shape || !shape->is_array()) throw Error(where + "expected a shape array");
    if (!offsets || !offsets->is_array() || offsets->size() != 2 || !isCount((*offsets)[0]) ||
        !isCount((*offsets)[1]))
      throw Error(where + "expected data_offsets [begin, end]");
    t.dtype = dtype->get<std::string>();
    const int size = dtypeSize(t.dtype);
    if (size == 0) throw Error(where + "unknown dtype \"" + t.dtype + "\"");
    std::uint64_t count = 1;
    for (const auto& entry : *shape) {
      if (!isCount(entry)) throw Error(where + "shape entries must be non-negative integers");
      const auto d = entry.get<std::uint64_t>();
      t.shape.push_back(std::int64_t(d));
      if (d != 0 && count > bytes.size() / d)  // checked before it can overflow
        throw Error(where + "shape " + shapeText(t.shape) + " exceeds the file");
      count *= d;
    }
    const auto b = (*offsets)[0].get<std::uint64_t>(), e = (*offsets)[1].get<std::uint64_t>();
    if (b > e || e - b != count * std::uint64_t(size))
      throw Error(where + "data_offsets [" + std::to_string(b) + ", " + std::to_string(e) +
                  "] do not hold shape " + shapeText(t.shape) + " of " + t.dtype);
    if (e > dataSize)
      throw Error(file + ": truncated: tensor \"" + name + "\" ends at byte " + std::to_string(e) +
                  " of a " + std::to_string(dataSize) + "-byte data section");
    spans.push_back({b, e, data.tensors.size()});
    data.tensors.push_back(std::move(t));
  }
  std::sort(spans.begin(), spans.end(),
            [](const Span& a, const Span& b) { return a.begin < b.begin; });
  std::uint64_t at = 0;
  for (const Span& s : spans) {
    if (s.begin != at)
      throw Error(file + ": corrupt: tensor \"" + data.tensors[s.index].name +
                  "\" does not start where the previous one ends (byte " + std::to_string(at) +
                  ")");
    data.tensors[s.index].bytes = bytes.substr(8 + n + s.begin, s.end - s.begin);
    at = s.end;
  }
  if (at != dataSize)
    throw Error(file + ": corrupt: the tensors cover " + std::to_string(at) + " bytes of a " +
                std::to_string(dataSize) + "-byte data section");
  std::vector<TensorRecord> ordered;
  for (const Span& s : spans) ordered.push_back(std::move(data.tensors[s.index]));
  data.tensors = std::move(ordered);
  return data;
}

SafetensorsData readSafetensors(const std::string& path) {
  return decodeSafetensors(readTextFile(path), path);
}

void writeSafetensors(const std::string& path, const SafetensorsData& data) {
  writeFileAtomic(path, encodeSafetensors(data));
}

void saveModel(const std::string& path, const ParamList<float>& params,
               const std::map<std::string, std::string>& metadata) {
  if (!littleEndianHost()) throw Error(path + ": model files need a little-endian host");
  SafetensorsData data;
  data.metadata = metadata;
  data.metadata.emplace("format", "pt");  // what PyTorch-side loaders (transformers) look for
  std::set<std::string> names;
  for (const auto& p : params) {
    if (!names.insert(p.name).second) throw Error(path + ": two parameters named " + p.name);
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

std::map<std::string, std::string> loadModel(const std::string& path,
                                             const ParamList<float>& params) {
  if (!littleEndianHost()) throw Error(path + ": model files need a little-endian host");
  const SafetensorsData data = readSafetensors(path);
  std::map<std::string, const TensorRecord*> byName;
  for (const auto& t : data.tensors) byName[t.name] = &t;
  std::set<std::string> wanted;
  for (const auto& p : params) {
    wanted.insert(p.name);
    const auto it = byName.find(p.name);
    if (it == byName.end()) throw Error(path + ": missing tensor \"" + p.name + "\"");
    const TensorRecord& t = *it->second;
    if (t.dtype != "F32")
      throw Error(path + ": tensor \"" + p.name + "\" is " + t.dtype + ", expected F32");
    if (t.shape != p.param->shape)
      throw Error(path + ": tensor \"" + p.name + "\" has shape " + shapeText(t.shape) +
                  ", the model expects " + shapeText(p.param->shape));
  }
  for (const auto& t : data.tensors)
    if (!wanted.count(t.name))
      throw Error(path + ": unexpected tensor \"" + t.name + "\" (not in the model)");
  for (const auto& p : params) {
    const TensorRecord& t = *byName[p.name];
    std::memcpy(p.param->value.data(), t.bytes.data(), t.bytes.size());
  }
  return data.metadata;
}

}  // namespace fsd::nn
