#include "stiff_integrator.hpp"

#include <boost/numeric/odeint.hpp>

namespace zbar::simulation::detail {

namespace odeint = boost::numeric::odeint;
using UVec = boost::numeric::ublas::vector<double>;
using UMat = boost::numeric::ublas::matrix<double>;
using Controller = odeint::rosenbrock4_controller<odeint::rosenbrock4<double>>;
using Dense = odeint::rosenbrock4_dense_output<Controller>;

struct StiffIntegrator::Impl {
  int n;
  Rhs rhs;
  Jacobian jacobian;
  Dense stepper;
  std::vector<double> jbuf;
  Impl(int n_, Rhs r, Jacobian j, double atol, double rtol, double max_dt)
      : n(n_), rhs(std::move(r)), jacobian(std::move(j)), stepper(Controller(atol, rtol, max_dt)),
        jbuf(static_cast<size_t>(n_ * n_)) {}
};

StiffIntegrator::StiffIntegrator(int n, Rhs rhs, Jacobian jacobian, double atol, double rtol, double max_step)
    : impl_(std::make_unique<Impl>(n, std::move(rhs), std::move(jacobian), atol, rtol, max_step)) {}

StiffIntegrator::~StiffIntegrator() = default;

void StiffIntegrator::initialize(const double* x0, double t0, double dt0) {
  UVec x(static_cast<size_t>(impl_->n));
  for (int i = 0; i < impl_->n; ++i) x[static_cast<size_t>(i)] = x0[i];
  impl_->stepper.initialize(x, t0, dt0);
}

std::pair<double, double> StiffIntegrator::do_step() {
  Impl& m = *impl_;
  auto sys = [&m](const UVec& x, UVec& dxdt, double t) { m.rhs(&x.data()[0], &dxdt.data()[0], t); };
  auto jac = [&m](const UVec& x, UMat& J, const double& t, UVec& dfdt) {
    m.jacobian(&x.data()[0], m.jbuf.data(), t, &dfdt.data()[0]);
    for (int i = 0; i < m.n; ++i)
      for (int j = 0; j < m.n; ++j) J(static_cast<size_t>(i), static_cast<size_t>(j)) = m.jbuf[static_cast<size_t>(i * m.n + j)];
  };
  return m.stepper.do_step(std::make_pair(sys, jac));
}

double StiffIntegrator::current_time() const { return impl_->stepper.current_time(); }

void StiffIntegrator::calc_state(double t, double* x) {
  UVec out(static_cast<size_t>(impl_->n));
  impl_->stepper.calc_state(t, out);
  for (int i = 0; i < impl_->n; ++i) x[i] = out[static_cast<size_t>(i)];
}

}  // namespace zbar::simulation::detail
