// `dataset stats`: the paper's Figure 3 (trajectory lengths, action counts after merging), the
// instructions' lengths and the vocabulary's reach, from the files of a built data set.
#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <optional>
#include <set>

#include "core/error.h"
#include "instructions/dataset.h"
#include "instructions/detail/manifest.h"
#include "instructions/tokenizer.h"

namespace fsd::instructions {

namespace fs = std::filesystem;

namespace {

void addTo(Histogram& h, double value) {
  const double x = (value - h.first_bin) / h.bin_width;
  const long long bin = std::max(
      0LL, static_cast<long long>(h.right_closed ? std::ceil(x - 1e-9) - 1 : std::floor(x)));
  if (static_cast<std::size_t>(bin) >= h.counts.size())
    h.counts.resize(static_cast<std::size_t>(bin) + 1, 0);
  ++h.counts[static_cast<std::size_t>(bin)];
}

bool isWord(const std::string& t) {
  return !(t.size() == 1 && std::ispunct(static_cast<unsigned char>(t[0])));
}

std::string histogramText(const char* title, const Histogram& h, const char* unit) {
  std::string s = std::string(title) + "\n";
  long long peak = 1;
  for (long long c : h.counts) peak = std::max(peak, c);
  char line[160];
  for (std::size_t i = 0; i < h.counts.size(); ++i) {
    const double lo = h.first_bin + h.bin_width * static_cast<double>(i);
    const int bar = static_cast<int>(
        std::lround(40.0 * static_cast<double>(h.counts[i]) / static_cast<double>(peak)));
    std::snprintf(line, sizeof line, "  %5g-%-5g %-3s %8lld %s\n", lo, lo + h.bin_width, unit,
                  h.counts[i], std::string(static_cast<std::size_t>(bar), '#').c_str());
    s += line;
  }
  return s;
}

}  // namespace

DatasetStatistics datasetStatistics(const std::string& dir) {
  const fs::path root(dir);
  std::error_code ec;
  if (!fs::is_directory(root, ec))
    throw Error(dir + ": expected a data set folder, got no such folder");
  DatasetStatistics s;
  s.path_length_m.bin_width = 10;
  s.path_length_m.right_closed = true;
  s.action_count.bin_width = 5;
  s.instruction_words.bin_width = 10;
  // What to read: the splits the manifest names; without a manifest, the split files there are.
  // Stats describes what it finds and says what is missing (one warning each); `dataset verify`
  // is the check that fails.
  struct SplitFile {
    std::string split, file;
    long long expected = -1;  // the manifest's count; -1 without a manifest
  };
  std::vector<SplitFile> files;
  const fs::path manifest_path = root / "manifest.json";
  if (fs::exists(manifest_path, ec)) {
    const detail::Manifest m = detail::readManifest(manifest_path.string(), false);
    for (const detail::ManifestSplit& split : m.splits) {
      if (fs::exists(split.file, ec)) {
        files.push_back({split.name, split.file, split.episodes});
      } else {
        warn(split.file + ": missing: the manifest's split " + split.name + " of " +
             detail::episodeCount(split.episodes) + " is left out of the statistics");
      }
    }
  } else {
    warn(dir + ": no manifest.json: summarising the split files found");
    for (const char* split : kSplitNames) {
      const fs::path file = root / (std::string(split) + ".jsonl");
      if (fs::exists(file, ec)) files.push_back({split, file.string(), -1});
    }
  }
  std::optional<Tokenizer> vocab;
  if (fs::exists(root / "vocab.json", ec)) {
    vocab = Tokenizer::load((root / "vocab.json").string());
  } else {
    warn((root / "vocab.json").string() +
         ": missing: no vocabulary size, token count or <unk> rate");
  }
  long long val_tokens = 0, val_unk = 0, turned = 0, in_length = 0, in_actions = 0;
  double sum_len = 0, sum_actions = 0, sum_words = 0;
  std::set<std::string> texts;
  std::map<std::string, long long> totals;
  for (const auto& [split, file, expected] : files) {
    const auto eps = sim::loadEpisodes(file);
    if (expected >= 0 && static_cast<long long>(eps.size()) != expected) {
      warn(file + ": " + detail::episodeCount(static_cast<long long>(eps.size())) +
           ", but the manifest's split " + split + " has " + std::to_string(expected));
    }
    s.split_counts.push_back({split, static_cast<long long>(eps.size())});
    for (const sim::Episode& e : eps) {
      ++s.episodes;
      double len = 0;
      for (std::size_t i = 1; i < e.reference_path.size(); ++i) {
        len += norm(e.reference_path[i].position - e.reference_path[i - 1].position);
      }
      const double actions = static_cast<double>(e.reference_actions.size());
      const auto words = Tokenizer::split(e.instruction);
      const double nwords = static_cast<double>(std::count_if(words.begin(), words.end(), isWord));
      addTo(s.path_length_m, len);
      addTo(s.action_count, actions);
      addTo(s.instruction_words, nwords);
      sum_len += len;
      sum_actions += actions;
      sum_words += nwords;
      in_length += len >= 50 && len <= 150;
      in_actions += actions >= 20 && actions <= 50;
      bool turn = false;
      for (sim::Action a : e.reference_actions) {
        ++totals[sim::toString(a)];
        turn |= a == sim::Action::TurnLeft || a == sim::Action::TurnRight;
      }
      turned += turn;
      texts.insert(e.instruction);
      if (vocab && split == "train") s.train_tokens += static_cast<long long>(words.size());
      if (vocab && split != "train") {
        for (const std::string& w : words) {
          ++val_tokens;
          val_unk += vocab->id(w) == Tokenizer::kUnk;
        }
      }
    }
  }
  if (files.empty()) {
    throw Error(dir + ": expected train.jsonl, val_seen.jsonl or val_unseen.jsonl, found none");
  }
  if (s.episodes == 0) throw Error(dir + ": expected episodes to summarise, got none");
  const double n = static_cast<double>(s.episodes);
  s.mean_length_m = sum_len / n;
  s.mean_actions = sum_actions / n;
  s.mean_words = sum_words / n;
  s.within_50_150 = static_cast<double>(in_length) / n;
  s.within_20_50 = static_cast<double>(in_actions) / n;
  s.with_turn = static_cast<double>(turned) / n;
  s.distinct_instructions = static_cast<double>(texts.size()) / n;
  s.has_vocab = vocab.has_value();
  if (vocab) s.vocab_size = vocab->size();
  s.val_oov_rate = val_tokens ? static_cast<double>(val_unk) / static_cast<double>(val_tokens) : 0;
  for (sim::Action a : sim::kAllActions)
    s.action_totals.push_back({sim::toString(a), totals[sim::toString(a)]});
  return s;
}

std::string statisticsText(const DatasetStatistics& s) {
  std::string out;
  char line[1024];
  std::snprintf(line, sizeof line, "episodes: %lld (", s.episodes);
  out += line;
  for (std::size_t i = 0; i < s.split_counts.size(); ++i) {
    // Split names come from the manifest's keys.
    out += (i ? ", " : "") + printable(s.split_counts[i].first, 200) + " " +
           std::to_string(s.split_counts[i].second);
  }
  out += ")\n";
  std::snprintf(line, sizeof line,
                "trajectory length: mean %.1f m, %.1f %% within 50-150 m\n"
                "actions after merging (stop included): mean %.1f, %.1f %% within 20-50\n"
                "episodes with a turn: %.1f %%\n"
                "instruction length: mean %.1f words; distinct instructions %.1f %%\n",
                s.mean_length_m, 100 * s.within_50_150, s.mean_actions, 100 * s.within_20_50,
                100 * s.with_turn, s.mean_words, 100 * s.distinct_instructions);
  out += line;
  if (s.has_vocab) {
    std::snprintf(line, sizeof line,
                  "vocabulary: %zu tokens (train: %lld tokens); val <unk> rate %.3f %%\n",
                  s.vocab_size, s.train_tokens, 100 * s.val_oov_rate);
    out += line;
  } else {
    out += "vocabulary: none (no vocab.json)\n";
  }
  out += "action totals:";
  for (const auto& [name, count] : s.action_totals) {
    std::snprintf(line, sizeof line, " %s %lld", name.c_str(), count);
    out += line;
  }
  out += "\n";
  out += histogramText("trajectory length (Figure 3a):", s.path_length_m, "m");
  out += histogramText("actions per episode (Figure 3b):", s.action_count, "");
  out += histogramText("instruction length in words:", s.instruction_words, "");
  return out;
}

}  // namespace fsd::instructions
