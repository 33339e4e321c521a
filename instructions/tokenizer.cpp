#include "instructions/tokenizer.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>

#include "core/files.h"
#include "core/json_reader.h"

namespace fsd::instructions {
namespace {

bool isLetter(char c) {
  return std::isalpha(static_cast<unsigned char>(c)) != 0;
}
bool isDigit(char c) {
  return std::isdigit(static_cast<unsigned char>(c)) != 0;
}
bool isNumberToken(const std::string& t) {
  return !t.empty() && isDigit(t[0]);
}

}  // namespace

std::optional<double> Tokenizer::numberValue(const std::string& token) {
  if (!isNumberToken(token)) return std::nullopt;
  std::string digits;
  for (char c : token)
    if (c != ',') digits += c;
  char* end = nullptr;
  const double v = std::strtod(digits.c_str(), &end);
  if (end != digits.c_str() + digits.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::vector<double> Tokenizer::tokenValues() const {
  std::vector<double> out;
  for (const std::string& t : tokens_)
    out.push_back(numberValue(t).value_or(std::numeric_limits<double>::quiet_NaN()));
  return out;
}

const std::vector<std::string>& Tokenizer::specialTokens() {
  static const std::vector<std::string> specials = {"<pad>", "<unk>", "<bos>", "<eos>", "<num>"};
  return specials;
}

std::vector<std::string> Tokenizer::split(const std::string& text) {
  std::vector<std::string> out;
  const std::size_t n = text.size();
  std::size_t i = 0;
  while (i < n) {
    const char c = text[i];
    if (isLetter(c)) {
      std::string w;
      while (i < n) {
        if (isLetter(text[i])) {
          w += static_cast<char>(std::tolower(static_cast<unsigned char>(text[i])));
          ++i;
        } else if ((text[i] == '-' || text[i] == '\'') && i + 1 < n && isLetter(text[i + 1])) {
          w += text[i];
          ++i;
        } else {
          break;
        }
      }
      out.push_back(w);
    } else if (isDigit(c)) {
      // "30", "2.5" and "1,000" are one number each; "30m" splits into "30" and "m".
      std::string num;
      while (i < n && (isDigit(text[i]) ||
                       ((text[i] == '.' || text[i] == ',') && i + 1 < n && isDigit(text[i + 1])))) {
        if (text[i] != ',') num += text[i];
        ++i;
      }
      out.push_back(num);
    } else {
      if (c == ',' || c == '.' || c == ';' || c == ':') out.push_back(std::string(1, c));
      ++i;  // other punctuation, spaces and non-ASCII bytes separate words and are dropped
    }
  }
  return out;
}

void Tokenizer::reindex() {
  index_.clear();
  for (std::size_t i = 0; i < tokens_.size(); ++i)
    index_[tokens_[i]] = static_cast<std::int32_t>(i);
}

Tokenizer Tokenizer::build(const std::vector<std::string>& texts, const Config& config) {
  std::map<std::string, std::int64_t> counts;
  for (const std::string& t : texts) {
    for (const std::string& w : split(t)) ++counts[w];
  }
  std::vector<std::pair<std::string, std::int64_t>> words(counts.begin(), counts.end());
  std::stable_sort(words.begin(), words.end(),
                   [](const auto& a, const auto& b) { return a.second > b.second; });
  Tokenizer tok;
  tok.config_ = config;
  for (const std::string& s : specialTokens()) {
    tok.tokens_.push_back(s);
    tok.counts_.push_back(0);
  }
  for (const auto& [w, c] : words) {
    if (c < config.min_count) continue;
    if (config.max_size > 0 && tok.tokens_.size() >= static_cast<std::size_t>(config.max_size))
      break;
    tok.tokens_.push_back(w);
    tok.counts_.push_back(c);
  }
  tok.reindex();
  return tok;
}

std::int32_t Tokenizer::id(const std::string& token) const {
  const auto it = index_.find(token);
  if (it != index_.end()) return it->second;
  return isNumberToken(token) ? kNum : kUnk;
}

const std::string& Tokenizer::token(std::int32_t id) const {
  if (id < 0 || static_cast<std::size_t>(id) >= tokens_.size()) return specialTokens()[kUnk];
  return tokens_[static_cast<std::size_t>(id)];
}

std::vector<std::int32_t> Tokenizer::encode(const std::string& text, bool add_bos_eos) const {
  std::vector<std::int32_t> ids;
  if (add_bos_eos) ids.push_back(kBos);
  for (const std::string& w : split(text)) ids.push_back(id(w));
  if (add_bos_eos) ids.push_back(kEos);
  return ids;
}

std::string Tokenizer::decode(const std::vector<std::int32_t>& ids) const {
  std::string out;
  for (std::int32_t i : ids) {
    if (i == kPad || i == kBos || i == kEos) continue;
    const std::string& t = token(i);
    const bool punct = t.size() == 1 && (t == "," || t == "." || t == ";" || t == ":");
    if (!out.empty() && !punct) out += ' ';
    out += t;
  }
  return out;
}

std::string Tokenizer::toJson() const {
  json::Json doc;
  doc["schema"] = kVocabSchema;
  doc["config"] = {{"min_count", config_.min_count}, {"max_size", config_.max_size}};
  doc["specials"] = specialTokens();
  doc["tokens"] = tokens_;
  doc["counts"] = counts_;
  return doc.dump() + "\n";
}

Tokenizer Tokenizer::fromJson(const std::string& text, const std::string& label) {
  const json::Json doc = json::parse(text, label);
  json::ObjectReader r(label, doc, "");
  const json::Json& schema = r.require("schema", std::string("\"") + kVocabSchema + "\"");
  if (schema != kVocabSchema) {
    json::failValue(label, "/schema", std::string("\"") + kVocabSchema + "\"", schema);
  }
  Tokenizer tok;
  if (const json::Json* cfg = r.get("config")) {
    json::ObjectReader c(label, *cfg, "/config");
    tok.config_.min_count =
        static_cast<int>(c.optionalInteger("min_count", 1, 1 << 30).value_or(1));
    tok.config_.max_size = static_cast<int>(c.optionalInteger("max_size", 0, 1 << 30).value_or(0));
    c.finish();
  }
  r.get("specials");  // informative: the specials are fixed by the format
  const json::Json& tokens = r.require("tokens", "an array of token strings");
  const auto& specials = specialTokens();
  if (!tokens.is_array() || tokens.size() < specials.size()) {
    json::failValue(label, "/tokens", "an array starting with the special tokens", tokens);
  }
  for (std::size_t i = 0; i < tokens.size(); ++i) {
    const std::string ptr = json::childPointer("/tokens", i);
    if (!tokens[i].is_string() || tokens[i].get<std::string>().empty()) {
      json::failValue(label, ptr, "a non-empty string", tokens[i]);
    }
    const std::string t = tokens[i].get<std::string>();
    if (i < specials.size() && t != specials[i]) {
      json::failValue(label, ptr, "\"" + specials[i] + "\"", tokens[i]);
    }
    tok.tokens_.push_back(t);
  }
  if (const json::Json* counts = r.get("counts")) {
    if (!counts->is_array() || counts->size() != tokens.size()) {
      json::failValue(label, "/counts", "an array as long as /tokens", *counts);
    }
    for (std::size_t i = 0; i < counts->size(); ++i) {
      const json::Json& c = (*counts)[i];
      if (!c.is_number_integer() || c.get<std::int64_t>() < 0) {
        json::failValue(label, json::childPointer("/counts", i), "a non-negative integer", c);
      }
      tok.counts_.push_back(c.get<std::int64_t>());
    }
  } else {
    tok.counts_.assign(tok.tokens_.size(), 0);
  }
  r.finish();
  tok.reindex();
  if (tok.index_.size() != tok.tokens_.size()) {
    for (std::size_t i = 0; i < tok.tokens_.size(); ++i) {
      if (tok.index_.at(tok.tokens_[i]) != static_cast<std::int32_t>(i)) {
        json::failValue(label, json::childPointer("/tokens", tok.index_.at(tok.tokens_[i])),
                        "a token that appears once", tokens[tok.index_.at(tok.tokens_[i])]);
      }
    }
  }
  return tok;
}

Tokenizer Tokenizer::load(const std::string& path) {
  return fromJson(readTextFile(path), path);
}

void Tokenizer::save(const std::string& path) const {
  writeFileAtomic(path, toJson());
}

}  // namespace fsd::instructions
