#pragma once
// A thin wrapper over Boost.Odeint's rosenbrock4 with step-size control and dense output.
// It sits in its own translation unit compiled as C++17: Boost 1.74's uBLAS (the state
// and matrix types rosenbrock4 requires) still calls std::allocator members that C++20
// removed. This header is plain C++17 so both sides can include it.

#include <functional>
#include <memory>
#include <utility>

namespace zbar::simulation::detail {

class StiffIntegrator {
 public:
  using Rhs = std::function<void(const double* x, double* dxdt, double t)>;
  // J is row-major n x n.
  using Jacobian = std::function<void(const double* x, double* J, double t, double* dfdt)>;

  StiffIntegrator(int n, Rhs rhs, Jacobian jacobian, double absolute_tolerance, double relative_tolerance,
                  double max_step);
  ~StiffIntegrator();
  StiffIntegrator(const StiffIntegrator&) = delete;
  StiffIntegrator& operator=(const StiffIntegrator&) = delete;

  void initialize(const double* x0, double t0, double dt0);
  // One accepted step; returns its (start, end) times.
  std::pair<double, double> do_step();
  double current_time() const;
  void calc_state(double t, double* x);

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace zbar::simulation::detail
