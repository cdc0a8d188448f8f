// Small fixed-size vector maths templated on the scalar (float or double) used by the collision
// queries. Everything here is header-only, allocation-free and noexcept: it runs inside the tick.
#pragma once

#include <cmath>

#include "tactus/core/vec.hpp"

namespace tactus::haptics {

template <class T>
struct V3 {
  T x = 0;
  T y = 0;
  T z = 0;
  constexpr V3 operator+(const V3& o) const noexcept { return {x + o.x, y + o.y, z + o.z}; }
  constexpr V3 operator-(const V3& o) const noexcept { return {x - o.x, y - o.y, z - o.z}; }
  constexpr V3 operator-() const noexcept { return {-x, -y, -z}; }
  constexpr V3 operator*(T s) const noexcept { return {x * s, y * s, z * s}; }
  constexpr T operator[](int i) const noexcept { return i == 0 ? x : (i == 1 ? y : z); }
};

template <class T>
constexpr T dot(const V3<T>& a, const V3<T>& b) noexcept {
  return a.x * b.x + a.y * b.y + a.z * b.z;
}
template <class T>
constexpr V3<T> cross(const V3<T>& a, const V3<T>& b) noexcept {
  return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T>
inline T length(const V3<T>& a) noexcept {
  return std::sqrt(dot(a, a));
}

template <class T>
constexpr V3<T> to_v3(const Vec3& v) noexcept {
  return {static_cast<T>(v.x), static_cast<T>(v.y), static_cast<T>(v.z)};
}
template <class T>
constexpr Vec3 to_vec3(const V3<T>& v) noexcept {
  return {static_cast<double>(v.x), static_cast<double>(v.y), static_cast<double>(v.z)};
}

/// Closest point on triangle (a, b, c) to p (Ericson, Real-Time Collision Detection, 5.1.5).
/// Also returns the barycentric weights of the point (wa, wb, wc).
template <class T>
inline V3<T> closest_point_on_triangle(const V3<T>& p, const V3<T>& a, const V3<T>& b, const V3<T>& c,
                                       T& wa, T& wb, T& wc) noexcept {
  const V3<T> ab = b - a, ac = c - a, ap = p - a;
  const T d1 = dot(ab, ap), d2 = dot(ac, ap);
  if (d1 <= 0 && d2 <= 0) { wa = 1; wb = 0; wc = 0; return a; }
  const V3<T> bp = p - b;
  const T d3 = dot(ab, bp), d4 = dot(ac, bp);
  if (d3 >= 0 && d4 <= d3) { wa = 0; wb = 1; wc = 0; return b; }
  const T vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const T v = d1 / (d1 - d3);
    wa = 1 - v; wb = v; wc = 0;
    return a + ab * v;
  }
  const V3<T> cp = p - c;
  const T d5 = dot(ab, cp), d6 = dot(ac, cp);
  if (d6 >= 0 && d5 <= d6) { wa = 0; wb = 0; wc = 1; return c; }
  const T vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const T w = d2 / (d2 - d6);
    wa = 1 - w; wb = 0; wc = w;
    return a + ac * w;
  }
  const T va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const T w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
    wa = 0; wb = 1 - w; wc = w;
    return b + (c - b) * w;
  }
  const T denom = T(1) / (va + vb + vc);
  const T v = vb * denom, w = vc * denom;
  wa = 1 - v - w; wb = v; wc = w;
  return a + ab * v + ac * w;
}

}  // namespace tactus::haptics
