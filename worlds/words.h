// The world's fixed vocabulary (DESIGN.md, "The world's words"): shapes, colours with their
// rgb, window styles, roofs and city styles. The spelling of every word here is part of the
// file format, so that every build reads every other build's files.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace fsd::worlds {

enum class Shape { Box, Cylinder, Tiered, Pagoda, LShape, Dome, House, Tree };
enum class Color {
  White,
  Grey,
  Black,
  Red,
  Orange,
  Yellow,
  Green,
  Blue,
  Brown,
  Beige,
  Pink,
  Purple
};
enum class Windows { None, Grid, Louvered, Fan, Ribbon, Glass };
enum class Roof { Flat, Pitched, Flared, Dome, Spire };
enum class Style { Downtown, Industrial, Park, Village, Harbor };

struct Rgb {
  std::uint8_t r = 0, g = 0, b = 0;
  bool operator==(const Rgb& o) const { return r == o.r && g == o.g && b == o.b; }
  bool operator!=(const Rgb& o) const { return !(*this == o); }
};

constexpr std::array<Shape, 8> kAllShapes = {Shape::Box,    Shape::Cylinder, Shape::Tiered,
                                             Shape::Pagoda, Shape::LShape,   Shape::Dome,
                                             Shape::House,  Shape::Tree};
constexpr std::array<Color, 12> kAllColors = {
    Color::White, Color::Grey, Color::Black, Color::Red,   Color::Orange, Color::Yellow,
    Color::Green, Color::Blue, Color::Brown, Color::Beige, Color::Pink,   Color::Purple};
constexpr std::array<Windows, 6> kAllWindows = {Windows::None, Windows::Grid,   Windows::Louvered,
                                                Windows::Fan,  Windows::Ribbon, Windows::Glass};
constexpr std::array<Roof, 5> kAllRoofs = {Roof::Flat, Roof::Pitched, Roof::Flared, Roof::Dome,
                                           Roof::Spire};
constexpr std::array<Style, 5> kAllStyles = {Style::Downtown, Style::Industrial, Style::Park,
                                             Style::Village, Style::Harbor};

// The file spelling of each word.
std::string_view toString(Shape s);
std::string_view toString(Color c);
std::string_view toString(Windows w);
std::string_view toString(Roof r);
std::string_view toString(Style s);

// Parsing accepts exactly the file spelling, plus the documented aliases: "gray" for grey.
std::optional<Shape> parseShape(std::string_view word);
std::optional<Color> parseColor(std::string_view word);
std::optional<Windows> parseWindows(std::string_view word);
std::optional<Roof> parseRoof(std::string_view word);
std::optional<Style> parseStyle(std::string_view word);

// "box, cylinder, ..." for error messages.
std::string shapeWords();
std::string colorWords();
std::string windowWords();
std::string roofWords();
std::string styleWords();

// The rgb a colour word stands for, and the word nearest to an rgb (squared distance in rgb).
Rgb colorRgb(Color c);
Color nearestColor(Rgb rgb);

// The roof a shape has when a file names none, and whether a roof word fits a shape.
// A tree has no roof: defaultRoof returns nullopt and every roof is refused.
std::optional<Roof> defaultRoof(Shape s);
bool roofAllowed(Shape s, Roof r);
std::string allowedRoofWords(Shape s);

}  // namespace fsd::worlds
