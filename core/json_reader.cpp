#include "core/json_reader.h"

#include <cmath>
#include <functional>
#include <set>
#include <vector>

namespace fsd::json {

namespace {
std::string lineColumn(const std::string& text, std::size_t offset) {
  std::size_t line = 1, col = 1;
  for (std::size_t i = 0; i < std::min(offset, text.size()); ++i) {
    if (text[i] == '\n') {
      ++line;
      col = 1;
    } else {
      ++col;
    }
  }
  return std::to_string(line) + ":" + std::to_string(col);
}

// Where the parser is, so that a duplicate key or a nesting too deep is named by its pointer.
// nlohmann reports neither: it keeps the last of two equal keys, and its dump and copy of a
// deeply nested value recurse until the stack overflows.
class ParseGuard {
 public:
  explicit ParseGuard(const std::string& label) : label_(label) {}

  // A SAX pass of its own, before the DOM parse: nlohmann's callback parser rescans the parent
  // array each time an object closes, which made an array of 100,000 objects take seconds.
  bool null() { return value(); }
  bool boolean(bool) { return value(); }
  bool number_integer(nlohmann::json::number_integer_t) { return value(); }
  bool number_unsigned(nlohmann::json::number_unsigned_t) { return value(); }
  bool number_float(nlohmann::json::number_float_t, const std::string&) { return value(); }
  bool string(std::string&) { return value(); }
  bool binary(nlohmann::json::binary_t&) { return value(); }
  bool start_object(std::size_t) { return open(true); }
  bool start_array(std::size_t) { return open(false); }
  bool end_object() { return close(); }
  bool end_array() { return close(); }
  bool key(std::string& k) {
    Level& top = stack_.back();
    top.key = k;
    if (!top.keys.insert(top.key).second) {
      throw Error(label_ + ": " + shortPointer() + ": expected each key once, got a second \"" +
                  (top.key.size() > 60 ? top.key.substr(0, 57) + "..." : top.key) + "\"");
    }
    return true;
  }
  // Syntax errors are left to the DOM parse, whose messages carry the position.
  bool parse_error(std::size_t, const std::string&, const nlohmann::json::exception&) {
    return false;
  }

 private:
  struct Level {
    bool object;
    std::set<std::string> keys;
    std::string key;
    long long index;
  };
  bool value() {
    if (!stack_.empty() && !stack_.back().object) ++stack_.back().index;
    return true;
  }
  bool open(bool object) {
    value();
    if (stack_.size() >= kMaxJsonDepth) {
      throw Error(label_ + ": " + shortPointer() + ": expected at most " +
                  std::to_string(kMaxJsonDepth) + " levels of nesting, got more");
    }
    stack_.push_back({object, {}, {}, -1});
    return true;
  }
  bool close() {
    stack_.pop_back();
    return true;
  }
  // The pointer of the current position, its middle cut when it is long.
  std::string shortPointer() const {
    std::vector<std::string> parts;
    for (const Level& l : stack_) parts.push_back(l.object ? l.key : std::to_string(l.index));
    std::string out;
    for (std::size_t i = 0; i < parts.size(); ++i) {
      if (parts.size() > 8 && i == 4) {
        out += "/...";
        i = parts.size() - 3;
      }
      out = childPointer(out, parts[i]);
    }
    return out.empty() ? std::string("/") : out;
  }
  const std::string& label_;
  std::vector<Level> stack_;
};

}  // namespace

Json parse(const std::string& text, const std::string& label) {
  try {
    ParseGuard guard(label);
    Json::sax_parse(text, &guard);
    return Json::parse(text);
  } catch (const nlohmann::json::out_of_range& e) {
    // 1e999 and the like: nlohmann refuses them without a position, so find the number.
    std::string what = e.what();
    const auto q0 = what.find('\'');
    const auto q1 = what.rfind('\'');
    std::string token = q0 != std::string::npos && q1 > q0 ? what.substr(q0 + 1, q1 - q0 - 1) : "";
    const auto at = token.empty() ? std::string::npos : text.find(token);
    throw Error(label + ":" + lineColumn(text, at == std::string::npos ? 0 : at) +
                ": expected a finite number, got " +
                (token.empty() ? "an overflowing number" : token) + " (too large to represent)");
  } catch (const nlohmann::json::parse_error& e) {
    // e.byte counts from 1 and points at the last byte read.
    const std::size_t end = std::min<std::size_t>(e.byte == 0 ? 0 : e.byte - 1, text.size());
    const std::string where = lineColumn(text, end);
    std::string what = e.what();
    // Drop nlohmann's "[json.exception.parse_error.101] parse error at line 1, column 2: ".
    const auto colon = what.find(": ");
    if (colon != std::string::npos) what = what.substr(colon + 2);
    if (text.find_first_not_of(" \t\r\n") == std::string::npos) what = "the file is empty";
    throw Error(label + ":" + where + ": expected valid JSON, got " + what);
  }
}

std::string describe(const Json& v) {
  if (v.is_object()) return "an object";
  if (v.is_array()) {
    return "an array of " + std::to_string(v.size()) + (v.size() == 1 ? " item" : " items");
  }
  if (v.is_number_float() && !std::isfinite(v.get<double>())) {
    return "a number too large to represent";
  }
  std::string s = v.dump();
  if (s.size() > 60) s = s.substr(0, 57) + "...";
  return s;
}

std::string childPointer(const std::string& pointer, const std::string& key) {
  std::string escaped;
  for (char c : key) {
    if (c == '~') {
      escaped += "~0";
    } else if (c == '/') {
      escaped += "~1";
    } else {
      escaped += c;
    }
  }
  return pointer + "/" + escaped;
}

std::string childPointer(const std::string& pointer, std::size_t index) {
  return pointer + "/" + std::to_string(index);
}

void failValue(const std::string& source, const std::string& pointer, const std::string& expected,
               const Json& value) {
  throw Error(source + ": " + (pointer.empty() ? "/" : pointer) + ": expected " + expected +
              ", got " + describe(value));
}

double finiteNumber(const std::string& source, const std::string& pointer, const Json& value,
                    const std::string& expected) {
  if (!value.is_number()) failValue(source, pointer, expected, value);
  const double d = value.get<double>();
  if (!std::isfinite(d)) failValue(source, pointer, "a finite number", value);
  return d;
}

ObjectReader::ObjectReader(std::string source, const Json& value, std::string pointer)
    : source_(std::move(source)), value_(value), pointer_(std::move(pointer)) {
  if (!value_.is_object()) failValue(source_, pointer_, "an object", value_);
}

bool ObjectReader::has(const std::string& key) const {
  return value_.contains(key);
}

const Json* ObjectReader::get(const std::string& key) {
  const auto it = value_.find(key);
  if (it == value_.end()) return nullptr;
  consumed_.insert(key);
  return &*it;
}

const Json& ObjectReader::require(const std::string& key, const std::string& expected) {
  const Json* v = get(key);
  if (!v) {
    throw Error(source_ + ": " + pointerOf(key) + ": expected " + expected +
                ", got nothing (the field is missing)");
  }
  return *v;
}

void ObjectReader::failAt(const std::string& key, const std::string& expected) const {
  const auto it = value_.find(key);
  if (it == value_.end()) {
    throw Error(source_ + ": " + pointerOf(key) + ": expected " + expected +
                ", got nothing (the field is missing)");
  }
  failValue(source_, pointerOf(key), expected, *it);
}

void ObjectReader::fail(const std::string& expected, const std::string& got) const {
  throw Error(source_ + ": " + (pointer_.empty() ? "/" : pointer_) + ": expected " + expected +
              ", got " + got);
}

double ObjectReader::number(const std::string& key) {
  return finiteNumber(source_, pointerOf(key), require(key, "a number"));
}

std::optional<double> ObjectReader::optionalNumber(const std::string& key) {
  const Json* v = get(key);
  if (!v) return std::nullopt;
  return finiteNumber(source_, pointerOf(key), *v);
}

double ObjectReader::positive(const std::string& key) {
  const double d =
      finiteNumber(source_, pointerOf(key), require(key, "a positive number"), "a positive number");
  if (!(d > 0)) failAt(key, "a positive number");
  return d;
}

namespace {
long long checkedInteger(const std::string& source, const std::string& ptr, const Json& v,
                         long long min, long long max) {
  const std::string expected =
      "an integer from " + std::to_string(min) + " to " + std::to_string(max);
  if (v.is_number_integer()) {
    if (v.is_number_unsigned() &&
        v.get<unsigned long long>() > static_cast<unsigned long long>(max)) {
      failValue(source, ptr, expected, v);
    }
    const long long i = v.get<long long>();
    if (i < min || i > max) failValue(source, ptr, expected, v);
    return i;
  }
  // 3.0 is accepted as 3: JSON does not tell integers from floats.
  if (v.is_number_float()) {
    const double d = v.get<double>();
    if (std::isfinite(d) && d == std::floor(d) && d >= double(min) && d <= double(max)) {
      return static_cast<long long>(d);
    }
  }
  failValue(source, ptr, expected, v);
}
}  // namespace

long long ObjectReader::integer(const std::string& key, long long min, long long max) {
  return checkedInteger(source_, pointerOf(key), require(key, "an integer"), min, max);
}

std::optional<long long> ObjectReader::optionalInteger(const std::string& key, long long min,
                                                       long long max) {
  const Json* v = get(key);
  if (!v) return std::nullopt;
  return checkedInteger(source_, pointerOf(key), *v, min, max);
}

std::string ObjectReader::string(const std::string& key) {
  const Json& v = require(key, "a non-empty string");
  if (!v.is_string() || v.get<std::string>().empty()) {
    failValue(source_, pointerOf(key), "a non-empty string", v);
  }
  return v.get<std::string>();
}

std::optional<std::string> ObjectReader::optionalString(const std::string& key) {
  const Json* v = get(key);
  if (!v) return std::nullopt;
  if (!v->is_string()) failValue(source_, pointerOf(key), "a string", *v);
  return v->get<std::string>();
}

namespace {
std::vector<double> numberArray(const std::string& source, const std::string& ptr, const Json& v,
                                std::size_t count) {
  const std::string expected = "an array of " + std::to_string(count) + " numbers";
  if (!v.is_array() || v.size() != count) failValue(source, ptr, expected, v);
  std::vector<double> out;
  out.reserve(count);
  for (std::size_t i = 0; i < count; ++i) {
    out.push_back(finiteNumber(source, childPointer(ptr, i), v[i]));
  }
  return out;
}
}  // namespace

std::vector<double> ObjectReader::numbers(const std::string& key, std::size_t count) {
  const Json& v = require(key, "an array of " + std::to_string(count) + " numbers");
  return numberArray(source_, pointerOf(key), v, count);
}

std::optional<std::vector<double>> ObjectReader::optionalNumbers(const std::string& key,
                                                                 std::size_t count) {
  const Json* v = get(key);
  if (!v) return std::nullopt;
  return numberArray(source_, pointerOf(key), *v, count);
}

std::vector<std::string> ObjectReader::strings(const std::string& key) {
  const Json* v = get(key);
  std::vector<std::string> out;
  if (!v) return out;
  if (!v->is_array()) failValue(source_, pointerOf(key), "an array of strings", *v);
  for (std::size_t i = 0; i < v->size(); ++i) {
    const Json& s = (*v)[i];
    if (!s.is_string() || s.get<std::string>().empty()) {
      failValue(source_, childPointer(pointerOf(key), i), "a non-empty string", s);
    }
    out.push_back(s.get<std::string>());
  }
  return out;
}

Extras ObjectReader::finish() const {
  Extras extras;
  for (auto it = value_.begin(); it != value_.end(); ++it) {
    if (consumed_.count(it.key())) continue;
    warn(source_ + ": " + pointerOf(it.key()) + ": unknown field, kept");
    extras.fields.emplace_back(it.key(), it.value().dump());
  }
  return extras;
}

std::string dumpReadable(const Json& doc) {
  if (!doc.is_object() || doc.empty()) return doc.dump() + "\n";
  std::string out = "{\n";
  std::size_t i = 0;
  for (auto it = doc.begin(); it != doc.end(); ++it, ++i) {
    out += "  " + Json(it.key()).dump() + ": ";
    const Json& v = it.value();
    const bool listOfObjects = v.is_array() && !v.empty() && v.front().is_object();
    if (listOfObjects) {
      out += "[\n";
      for (std::size_t k = 0; k < v.size(); ++k) {
        out += "    " + v[k].dump() + (k + 1 < v.size() ? ",\n" : "\n");
      }
      out += "  ]";
    } else {
      out += v.dump();
    }
    out += i + 1 < doc.size() ? ",\n" : "\n";
  }
  return out + "}\n";
}

void putExtras(Json& out, const Extras& extras) {
  for (const auto& [key, text] : extras.fields) out[key] = Json::parse(text);
}

}  // namespace fsd::json
