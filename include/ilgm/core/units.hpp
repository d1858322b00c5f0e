// ilgm/core/units.hpp — π and the degree/radian conversions, defined once.
//
// The code converts angles with two expressions that differ in the last bit: x * (π / 180)
// rounds π / 180 first, x * π / 180 rounds the product x * π first. Each site keeps the
// arithmetic it always had, so every result stays bit-identical:
//   deg_to_rad / rad_to_deg               x * kRadPerDeg, x * kDegPerRad (a precomputed factor)
//   deg_to_rad_muldiv / rad_to_deg_muldiv x * kPi / 180, x * 180 / kPi (multiply, then divide)
// New code should use deg_to_rad / rad_to_deg.
#pragma once

namespace ilgm {

/// π: the double nearest to it (the same double as M_PI and C++20's std::numbers::pi).
inline constexpr double kPi = 3.14159265358979323846;
/// 2π (exact: doubling is exact in binary).
inline constexpr double kTwoPi = 2.0 * kPi;
/// π / 180: radians per degree.
inline constexpr double kRadPerDeg = kPi / 180.0;
/// 180 / π: degrees per radian.
inline constexpr double kDegPerRad = 180.0 / kPi;

/// degrees * (π / 180).
constexpr double deg_to_rad(double degrees) { return degrees * kRadPerDeg; }
/// radians * (180 / π).
constexpr double rad_to_deg(double radians) { return radians * kDegPerRad; }

/// degrees * π / 180 (the product first); the conversion of sim::WorldModel's object placement
/// and of `ilgm attempt`'s plan angles.
constexpr double deg_to_rad_muldiv(double degrees) { return degrees * kPi / 180.0; }
/// radians * 180 / π (the product first); `ilgm attempt`'s printed angles.
constexpr double rad_to_deg_muldiv(double radians) { return radians * 180.0 / kPi; }

}  // namespace ilgm
