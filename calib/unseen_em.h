#pragma once
// Maximum likelihood for an action's base model with unseen noise: u = w + eta, e = e0 - eta with w from the
// actuation mixture, e0 from the odometry-error mixture and eta ~ N(0, V) shared. EM with eta and the component
// pair as latent variables (each pair is a 6-D Gaussian); moment estimates cannot resolve an odometry error that
// is almost exactly minus the unseen motion, which real encoders give (their own error is a quantisation step).
#include <vector>

#include <Eigen/Dense>

#include "server/motion/gmm.h"

namespace ans::calib {

// Refines actuation, odometry and V in place from (u_i, e_i); components of V that start at zero stay zero.
// Returns the final log-likelihood.
double unseen_em(const std::vector<motion::Vec3>& u, const std::vector<motion::Vec3>& e, motion::Gmm3& actuation,
                 motion::Gmm3& odometry, Eigen::Matrix3d& V, int iterations = 200);

// One Gaussian each: the same model by Newton on the covariances' Cholesky factors given the 6-D sample covariance
// (EM crawls when the odometry's own error is tiny next to the unseen noise). Returns the log-likelihood.
double unseen_ml_gaussian(const std::vector<motion::Vec3>& u, const std::vector<motion::Vec3>& e,
                          motion::Gaussian3& actuation, motion::Gaussian3& odometry, Eigen::Matrix3d& V);

// The joint log-likelihood of (u_i, e_i) under the mixtures and V.
double unseen_log_likelihood(const std::vector<motion::Vec3>& u, const std::vector<motion::Vec3>& e,
                             const motion::Gmm3& actuation, const motion::Gmm3& odometry, const Eigen::Matrix3d& V);

// Mixtures: EM stops short of the maximum along the spreads when the odometry's own error is tiny next to V (its
// rate is the missing information's share, near 1 there). Newton on per-axis log scales of the actuation
// components, the odometry components and V (9 parameters, shapes kept) finishes it. Returns the log-likelihood.
double unseen_polish_scales(const std::vector<motion::Vec3>& u, const std::vector<motion::Vec3>& e,
                            motion::Gmm3& actuation, motion::Gmm3& odometry, Eigen::Matrix3d& V);

}  // namespace ans::calib
