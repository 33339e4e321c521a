#include "worlds/describe.h"

#include <algorithm>
#include <array>
#include <cctype>

namespace fsd::worlds {
namespace {

// Nouns that a building's tags or name may give it, in the order they win.
constexpr std::array<const char*, 14> kNamedNouns = {
    "lighthouse", "chimney", "crane",    "tank", "silo",  "warehouse", "container",
    "quay",       "pier",    "pavilion", "hall", "tower", "shed",      "kiosk"};

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

}  // namespace

HeightClass heightClass(double h) {
  if (h < 15) return HeightClass::Low;
  if (h < 40) return HeightClass::Mid;
  if (h < 80) return HeightClass::Tall;
  return HeightClass::VeryTall;
}

std::string heightWord(HeightClass c) {
  switch (c) {
    case HeightClass::Low: return "low";
    case HeightClass::Mid: return "";
    case HeightClass::Tall: return "tall";
    case HeightClass::VeryTall: return "very tall";
  }
  return "";
}

std::string shapeNoun(const Building& b) {
  const std::string name = lower(b.name);
  for (const char* noun : kNamedNouns) {
    if (b.hasTag(noun) || name == noun) {
      if (b.shape == Shape::Cylinder && std::string(noun) == "tower") return "cylindrical tower";
      return noun;
    }
  }
  switch (b.shape) {
    case Shape::Box: return "building";
    case Shape::Cylinder:
      return b.height >= 2 * b.size.x ? "cylindrical tower" : "cylindrical building";
    case Shape::Tiered: return "tiered tower";
    case Shape::Pagoda: return "pagoda-shaped building";
    case Shape::LShape: return "L-shaped building";
    case Shape::Dome: return "domed building";
    case Shape::House: return "house";
    case Shape::Tree: return "tree";
  }
  return "building";
}

std::string windowsPhrase(Windows w) {
  switch (w) {
    case Windows::None: return "";
    case Windows::Grid: return "many black windows";
    case Windows::Louvered: return "louvered windows";
    case Windows::Fan: return "fan-shaped windows";
    case Windows::Ribbon: return "ribbon windows";
    case Windows::Glass: return "a glass facade";
  }
  return "";
}

std::string describe(const Building& b) {
  std::string out = "the";
  const HeightClass hc = heightClass(b.height);
  const bool small = b.shape == Shape::House || b.shape == Shape::Tree;
  const std::string hw = (small && hc == HeightClass::Low) ? "" : heightWord(hc);
  if (!hw.empty()) out += " " + hw;
  out += " " + std::string(toString(b.color));
  out += " " + shapeNoun(b);
  std::vector<std::string> withs;
  if (b.roof == Roof::Spire) withs.push_back("a spire");
  const std::string wp = windowsPhrase(b.windows);
  if (!wp.empty()) withs.push_back(wp);
  if (!withs.empty()) {
    out += " with " + withs[0];
    for (std::size_t i = 1; i < withs.size(); ++i) out += " and " + withs[i];
  }
  return out;
}

}  // namespace fsd::worlds
