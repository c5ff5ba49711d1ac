// numpy 1.x arithmetic on the two kinds of values SMAClite computes with:
// scalars (Python numbers, np.float64 and np.float32 scalars) and length-2
// arrays (float32 or float64), with numpy 1.24's type rules, so that every
// intermediate of the port is rounded where upstream's is.
//
// Values are held as doubles; a float32 value is a double that a float holds
// exactly. An operation whose numpy result type is float32 casts its operands
// to float32 and rounds the double result to float32, which for + - * / and
// sqrt is the correctly rounded float32 result numpy computes.
//
// The rules (measured on numpy 1.24.2, scripts in tests/data/smaclite-upstream):
//  - scalar with scalar: float32 only when both are np.float32; a Python
//    number or an np.float64 makes float64 (np.float32(3) + 3.0 is float64);
//  - array with scalar: the array's type (value-based casting: a float32
//    array times np.float64(x) stays float32, the scalar cast to float32);
//  - array with array: float32 only when both are; an int64 array (a
//    direction, an obstacle corner, the attack point) behaves as float64;
//  - np.inner / np.dot of two arrays: a scalar of the promoted type, summed
//    as OpenBLAS's sdot / ddot do for two elements (x0*y0 + x1*y1, no fused
//    multiply-add); np.linalg.norm is the square root of that;
//  - np.array([a, b]) of scalars: float32 only when both are np.float32.
#pragma once

#include <cmath>

namespace seac::sim::smaclite {

// The float32 nearest v, as a double. The empty asm keeps the float in a
// register as it is: GCC 12's SLP vectoriser otherwise turned a pair of
// these double -> float -> double round trips into nothing at -O2.
inline double round32(double v) {
  float f = static_cast<float>(v);
#if defined(__GNUC__)
  asm("" : "+x"(f));
#endif
  return static_cast<double>(f);
}

// Python's `x ** 2` on a float (and numpy's on a float64 scalar): libm's
// pow(x, 2.0), which glibc rounds to within 0.54 ulp, so it is x * x when
// that product is exact and occasionally x * x's neighbour otherwise. The
// exact case is decided without calling pow (Dekker's product); the rest
// calls glibc's pow through a volatile exponent so that the compiler cannot
// fold it into x * x.
inline double pow2(double v) {
  const double p = v * v;
  if (v == 0) return p;
  const double a = std::fabs(v);
  if (a > 0x1p-450 && a < 0x1p+450) {
    const double c = 134217729.0 * v;  // 2^27 + 1: Veltkamp's split
    const double hi = c - (c - v);
    const double lo = v - hi;
    const double err = ((hi * hi - p) + 2.0 * hi * lo) + lo * lo;
    if (err == 0) return p;
  }
  static volatile double two = 2.0;
  return std::pow(v, two);
}

// A scalar: its value and whether numpy holds it as np.float32.
struct Num {
  double v = 0.0;
  bool f32 = false;
};
inline Num f64(double v) { return Num{v, false}; }
inline Num f32(double v) { return Num{round32(v), true}; }

// A length-2 numpy array.
struct Vec {
  double x = 0.0, y = 0.0;
  bool f32 = false;
  Num operator[](int i) const { return Num{i == 0 ? x : y, f32}; }
  bool any() const { return x != 0.0 || y != 0.0; }
};
inline Vec vec64(double x, double y) { return Vec{x, y, false}; }
inline Vec vec32(double x, double y) { return Vec{round32(x), round32(y), true}; }
// np.array([a, b]).
inline Vec make_vec(Num a, Num b) { return Vec{a.v, b.v, a.f32 && b.f32}; }

inline Num fix(double r, bool f) { return Num{f ? round32(r) : r, f}; }
inline Num operator+(Num a, Num b) { return fix(a.v + b.v, a.f32 && b.f32); }
inline Num operator-(Num a, Num b) { return fix(a.v - b.v, a.f32 && b.f32); }
inline Num operator*(Num a, Num b) { return fix(a.v * b.v, a.f32 && b.f32); }
inline Num operator/(Num a, Num b) { return fix(a.v / b.v, a.f32 && b.f32); }
inline Num operator-(Num a) { return Num{-a.v, a.f32}; }
// Python's `x ** 2` (an np.float32 scalar squared is float64, as above).
inline Num sq(Num a) { return f64(pow2(a.v)); }
inline Num sqrt(Num a) { return fix(std::sqrt(a.v), a.f32); }
inline Num abs(Num a) { return Num{std::fabs(a.v), a.f32}; }
// Python's min / max keep the object (and so the type) they return.
inline Num py_min(Num a, Num b) { return b.v < a.v ? b : a; }
inline Num py_max(Num a, Num b) { return b.v > a.v ? b : a; }

inline Vec fixv(double x, double y, bool f) {
  return f ? Vec{round32(x), round32(y), true} : Vec{x, y, false};
}
inline Vec operator+(Vec a, Vec b) { return fixv(a.x + b.x, a.y + b.y, a.f32 && b.f32); }
inline Vec operator-(Vec a, Vec b) { return fixv(a.x - b.x, a.y - b.y, a.f32 && b.f32); }
inline Vec operator-(Vec a) { return Vec{-a.x, -a.y, a.f32}; }
// Array with scalar: the array's type; a float32 array casts the scalar first.
inline Vec operator*(Vec a, Num s) {
  const double k = a.f32 ? round32(s.v) : s.v;
  return fixv(a.x * k, a.y * k, a.f32);
}
inline Vec operator*(Num s, Vec a) {
  const double k = a.f32 ? round32(s.v) : s.v;
  return fixv(k * a.x, k * a.y, a.f32);
}
inline Vec operator/(Vec a, Num s) {
  const double k = a.f32 ? round32(s.v) : s.v;
  return fixv(a.x / k, a.y / k, a.f32);
}
inline Vec operator+(Vec a, Num s) {
  const double k = a.f32 ? round32(s.v) : s.v;
  return fixv(a.x + k, a.y + k, a.f32);
}

// np.inner(a, b) / a.dot(b) for two length-2 arrays.
inline Num inner(Vec a, Vec b) {
  if (a.f32 && b.f32) {
    const float p0 = static_cast<float>(a.x) * static_cast<float>(b.x);
    const float p1 = static_cast<float>(a.y) * static_cast<float>(b.y);
    return Num{static_cast<double>(p0 + p1), true};
  }
  const double p0 = a.x * b.x;
  const double p1 = a.y * b.y;
  return Num{p0 + p1, false};
}
inline Num norm(Vec a) { return sqrt(inner(a, a)); }
inline Vec normalize(Vec a) { return a / norm(a); }
// rvo2.py's det: a[0] * b[1] - a[1] * b[0], on the arrays' element scalars.
inline Num det(Vec a, Vec b) { return a[0] * b[1] - a[1] * b[0]; }
// a.sum() of a length-2 array.
inline Num sum(Vec a) { return fix(a.x + a.y, a.f32); }
inline Vec vabs(Vec a) { return Vec{std::fabs(a.x), std::fabs(a.y), a.f32}; }

}  // namespace seac::sim::smaclite
