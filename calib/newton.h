#pragma once
// A small maximiser for smooth functions of a few parameters (likelihoods): Newton steps with central-difference
// derivatives, a backtracking line search and step sizes adapted to the curvature; intervals from the Hessian.
#include <functional>
#include <vector>

#include <Eigen/Dense>

namespace ans::calib {

struct NewtonResult {
  std::vector<double> x;
  Eigen::MatrixXd hessian;
  double f = 0.0;
};

// lo bounds each parameter from below; h: initial finite-difference steps.
NewtonResult newton_maximize(const std::function<double(const std::vector<double>&)>& f, std::vector<double> x,
                             std::vector<double> h, const std::vector<double>& lo, int max_iter = 12);

// Standard errors from the observed information (-H); zeros where it is not positive definite.
std::vector<double> standard_errors(const Eigen::MatrixXd& H);

}  // namespace ans::calib
