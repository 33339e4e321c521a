// The text tokenizer (the paper's TTM input): a word-level vocabulary built from the training
// split and saved as `fsdvln.vocab/1`. Text is lower-cased and split into words (hyphenated and
// apostrophe words stay whole: "pagoda-shaped"), numbers and the punctuation that marks clauses
// (, . ; :); a word it has never seen encodes as <unk> and an unseen number as <num>, so a
// person's own instruction always encodes.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

namespace fsd::instructions {

inline constexpr const char* kVocabSchema = "fsdvln.vocab/1";

class Tokenizer {
 public:
  struct Config {
    int min_count = 1;  // a word seen fewer times in training is left out of the vocabulary
    int max_size = 0;   // 0: no cap; otherwise the most frequent words (ties alphabetical)
  };

  // Fixed ids of the special tokens.
  static constexpr std::int32_t kPad = 0, kUnk = 1, kBos = 2, kEos = 3, kNum = 4;
  static const std::vector<std::string>& specialTokens();

  // The words of a text, normalised, before lookup.
  static std::vector<std::string> split(const std::string& text);

  // Builds the vocabulary from training texts: specials first, then words by descending count,
  // ties in alphabetical order, so the same texts give the same ids.
  static Tokenizer build(const std::vector<std::string>& texts, const Config& config);
  static Tokenizer build(const std::vector<std::string>& texts) { return build(texts, Config()); }

  std::vector<std::int32_t> encode(const std::string& text, bool add_bos_eos = false) const;
  // The value of a number token ("30", "2.5", "1,000" -> 1000); nullopt for words and specials.
  static std::optional<double> numberValue(const std::string& token);
  // numberValue of every id, NaN where there is none.
  std::vector<double> tokenValues() const;
  std::string decode(const std::vector<std::int32_t>& ids) const;
  std::int32_t id(const std::string& token) const;  // kUnk (or kNum for a number) when unknown
  const std::string& token(std::int32_t id) const;  // "<unk>" for an id out of range
  std::size_t size() const { return tokens_.size(); }

  // `fsdvln.vocab/1` text, and reading it back with the one-line errors of DESIGN.md.
  std::string toJson() const;
  static Tokenizer fromJson(const std::string& text, const std::string& label);
  static Tokenizer load(const std::string& path);
  void save(const std::string& path) const;

 private:
  Config config_;
  std::vector<std::string> tokens_;
  std::vector<std::int64_t> counts_;  // training counts, 0 for the specials
  std::unordered_map<std::string, std::int32_t> index_;
  void reindex();
};

}  // namespace fsd::instructions
