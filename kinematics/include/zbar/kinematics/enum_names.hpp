#pragma once
// Every enum's names are spelled once, in the ToString/FromString pair declared beside it
// (as Ceres's types.h does), with a constexpr array of its values; these helpers build the
// lists that messages and help text quote from them, so a new value shows up everywhere.

#include <array>
#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace zbar {

// "a, b or c" (each wrapped in `quote`), from ToString of every value.
template <class E, std::size_t N>
std::string name_list(const std::array<E, N>& values, std::string_view quote = "") {
  std::string s;
  for (std::size_t i = 0; i < N; ++i) {
    if (i > 0) s += i + 1 == N ? " or " : ", ";
    s += quote;
    s += ToString(values[i]);
    s += quote;
  }
  return s;
}

// The names of every value, in order (for a command line's choice of values).
template <class E, std::size_t N>
std::vector<std::string> names_of(const std::array<E, N>& values) {
  std::vector<std::string> out;
  for (E v : values) out.emplace_back(ToString(v));
  return out;
}

// The value whose ToString is `name`: the body of every FromString.
template <class E, std::size_t N>
bool value_named(const std::array<E, N>& values, std::string_view name, E* out) {
  for (E v : values)
    if (name == ToString(v)) {
      *out = v;
      return true;
    }
  return false;
}

}  // namespace zbar
