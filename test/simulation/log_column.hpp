#pragma once
// The index of a named column in the virtual loader's log (simulation::log_columns()), for
// the simulation tests; a name that is not there fails the test.
#include <cstddef>
#include <string>

#include <gtest/gtest.h>

#include "zbar/simulation/simulate.hpp"

namespace zbar::simulation::test {

inline int column(const std::string& name) {
  const auto& c = log_columns();
  for (std::size_t i = 0; i < c.size(); ++i)
    if (c[i] == name) return static_cast<int>(i);
  ADD_FAILURE() << "no column " << name;
  return 0;
}

}  // namespace zbar::simulation::test
