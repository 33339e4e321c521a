// Village: irregular lanes that wander across the city and branch, small pitched-roof houses
// lining them (turned to face the lane), barns and trees between.
#include <algorithm>
#include <cmath>

#include "worlds/detail/generator_buildings.h"
#include "worlds/detail/generator_landmarks.h"
#include "worlds/detail/generator_styles.h"

namespace fsd::worlds::gen {
namespace {

Building villageLandmark(City& city, Vec2 at, double foot) {
  Rng& rng = city.rng();
  if (rng.chance(0.3)) {
    // The church: a box with a spire.
    Building b = makeBox(at, foot * rng.uniform(0.5, 0.8), foot * rng.uniform(0.7, 1.0),
                         rng.uniform(25, 55), rng.uniform(-90, 90));
    addSpire(b, rng.uniform(0.3, 0.5));
    b.windows = rng.pickIfRange({Windows::None, Windows::Grid, Windows::Louvered});
    paint(b,
          rng.pickIfRange({Color::White, Color::Beige, Color::Grey, Color::Brown, Color::Red,
                           Color::Yellow, Color::Pink}),
          rng);
    return b;
  }
  Building b = genericLandmark(
      city, at, std::min(foot, 20.0),
      {Shape::Cylinder, Shape::Tiered, Shape::Dome, Shape::Pagoda, Shape::Box},
      {Color::Red, Color::Orange, Color::Yellow, Color::Purple, Color::Pink, Color::White,
       Color::Blue, Color::Green, Color::Brown, Color::Black, Color::Beige, Color::Grey},
      {Windows::None, Windows::Grid, Windows::Louvered}, 22, 60);
  if (b.shape == Shape::Cylinder) b.tags.push_back("tower");
  return b;
}

// Shortens a -> b to where it leaves the square [-lim, lim]^2 (a is inside); false when b was
// already inside.
bool clipToSquare(Vec2 a, Vec2& b, double lim) {
  const Vec2 d = b - a;
  double t = 1;
  for (int axis = 0; axis < 2; ++axis) {
    const double o = axis == 0 ? a.x : a.y, v = axis == 0 ? d.x : d.y;
    if (o + v > lim) t = std::min(t, (lim - o) / v);
    if (o + v < -lim) t = std::min(t, (-lim - o) / v);
  }
  b = a + t * d;
  return t < 1;
}

// A lane wandering from `start` along `heading`, bending a little at every joint.
void wanderingLane(City& city, Vec2 start, double heading, int maxSegments, double width) {
  Rng& rng = city.rng();
  const double lim = city.half();
  Vec2 a = start;
  for (int i = 0; i < maxSegments; ++i) {
    heading += degToRad(rng.uniform(-25, 25));
    Vec2 b = a + rng.uniform(40, 80) * Vec2{std::cos(heading), std::sin(heading)};
    const bool left = clipToSquare(a, b, lim);
    city.addStreet(a, b, width);
    if (left) return;
    a = b;
  }
}

Building house(City& city, Vec2 at, double w, double d, double yaw) {
  Rng& rng = city.rng();
  Building b = makeBox(at, w, d, rng.uniform(6, 11), yaw);
  b.shape = Shape::House;
  b.roof = Roof::Pitched;
  b.roof_height = b.height * rng.uniform(0.3, 0.45);
  b.windows = rng.pickIfRange({Windows::Grid, Windows::None, Windows::None, Windows::Louvered});
  paint(b,
        rng.pickIfRange({Color::White, Color::White, Color::Beige, Color::Beige, Color::Pink,
                         Color::Yellow, Color::Brown, Color::Red, Color::Grey}),
        rng);
  return b;
}

// Houses on both sides of a street, turned to face it.
void lineStreet(City& city, const Street& s) {
  Rng& rng = city.rng();
  const Vec2 along = s.to - s.from;
  const double len = norm(along);
  const Vec2 dir = (1.0 / len) * along, side{-dir.y, dir.x};
  const double yaw = radToDeg(std::atan2(dir.y, dir.x));
  for (double sign : {1.0, -1.0}) {
    for (double t = rng.uniform(4, 12); t < len - 4; t += rng.uniform(13, 21)) {
      const double w = rng.uniform(8, 14), d = rng.uniform(7, 11);
      const double off = s.width / 2 + city.margin() + rng.uniform(1, 6) + d / 2;
      if (rng.chance(0.12)) continue;  // a gap: a garden, a gate
      city.place(house(city, s.from + t * dir + (sign * off) * side, w, d, yaw));
    }
  }
}

Building tree(City& city, Vec2 at) {
  Rng& rng = city.rng();
  const double d = rng.uniform(4, 8);
  Building t = makeRound(Shape::Tree, at, d, d * rng.uniform(1.2, 1.8));
  paint(t, Color::Green, rng);
  return t;
}

}  // namespace

void buildVillage(City& city) {
  Rng& rng = city.rng();
  const double h = city.half(), s = 2 * h;
  const int lanes = 2 + static_cast<int>(s / 250);
  for (int i = 0; i < lanes; ++i) {
    // From a point on the edge, heading roughly across the city.
    const int edge = rng.integerIfRange(0, 3);
    const double u = rng.uniform(-0.7, 0.7) * h;
    const Vec2 start = edge == 0   ? Vec2{-h, u}
                       : edge == 1 ? Vec2{h, u}
                       : edge == 2 ? Vec2{u, -h}
                                   : Vec2{u, h};
    const Vec2 target{rng.uniform(-0.3, 0.3) * h, rng.uniform(-0.3, 0.3) * h};
    const double heading = std::atan2(target.y - start.y, target.x - start.x);
    wanderingLane(city, start, heading, 40, rng.uniform(12, 14));
  }
  const int branches = static_cast<int>(s / 90);
  for (int i = 0; i < branches; ++i) {
    const Street from = city.streets()[static_cast<std::size_t>(
        rng.integerIfRange(0, static_cast<int>(city.streets().size()) - 1))];
    const Vec2 at = from.from + rng.uniform(0.2, 0.8) * (from.to - from.from);
    const double base = std::atan2(from.to.y - from.from.y, from.to.x - from.from.x);
    const double heading = base + (rng.chance(0.5) ? 1 : -1) * degToRad(rng.uniform(60, 110));
    wanderingLane(city, at, heading, rng.integerIfRange(2, 4), 12);
  }
  placeLandmarks(city, villageLandmark);

  const std::vector<Street> streets = city.streets();
  for (const Street& st : streets) lineStreet(city, st);
  // Farmsteads and barns off the lanes, trees wherever there is room.
  const double area = s * s;
  for (int i = 0, n = static_cast<int>(area / 9000); i < n; ++i) {
    const Vec2 at{rng.uniform(-h, h), rng.uniform(-h, h)};
    const bool barn = rng.chance(0.35);
    Building b = house(city, at, barn ? rng.uniform(14, 22) : rng.uniform(8, 13),
                       barn ? rng.uniform(9, 13) : rng.uniform(7, 10), rng.uniform(-180, 180));
    if (barn) paint(b, rng.pickIfRange({Color::Red, Color::Brown, Color::Grey}), rng);
    city.place(b);
  }
  for (int i = 0, n = static_cast<int>(area / 3500); i < n; ++i) {
    city.place(tree(city, {rng.uniform(-h, h), rng.uniform(-h, h)}));
  }
}

}  // namespace fsd::worlds::gen
