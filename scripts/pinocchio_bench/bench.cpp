// C++ side of scripts/compare_pinocchio.sh: per-function timing of Pinocchio on one URDF, at the states of
// examples/dynamics_timing.rs and with its rule (best of `repeats` rounds of a fixed number of calls).
//
//   bench <urdf> <frame> <pose|planar> [repeats]   prints `<name> <ns per call>` per line
#include <pinocchio/algorithm/cholesky.hpp>
#include <pinocchio/algorithm/crba.hpp>
#include <pinocchio/algorithm/frames.hpp>
#include <pinocchio/algorithm/jacobian.hpp>
#include <pinocchio/algorithm/kinematics.hpp>
#include <pinocchio/algorithm/rnea.hpp>
#include <pinocchio/parsers/urdf.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>

namespace pin = pinocchio;

template <class F> double best_ns(int repeats, int calls, F body) {
  for (int k = 0; k < calls / 10; ++k) body();
  double best = std::numeric_limits<double>::infinity();
  for (int r = 0; r < repeats; ++r) {
    auto t = std::chrono::steady_clock::now();
    for (int k = 0; k < calls; ++k) body();
    double ns = std::chrono::duration<double, std::nano>(std::chrono::steady_clock::now() - t).count();
    best = std::min(best, ns / calls);
  }
  return best;
}

int main(int argc, char** argv) {
  if (argc < 4) {
    std::fprintf(stderr, "usage: bench <urdf> <frame> <pose|planar> [repeats]\n");
    return 2;
  }
  pin::Model model;
  pin::urdf::buildModel(argv[1], model);
  pin::Data data(model);
  const auto frame = model.getFrameId(argv[2]);
  const bool planar = std::string(argv[3]) == "planar";
  const int repeats = argc > 4 ? std::atoi(argv[4]) : 7;
  const int n = model.nv;
  const int calls = std::max(50, 2000000 / (n * n + 20 * n));
  Eigen::VectorXd q(n), qd(n), qdd(n);
  for (int i = 0; i < n; ++i) {
    q[i] = 0.3 * std::sin(i + 1.0);
    qd[i] = 0.2 * std::cos(i + 1.0);
    qdd[i] = 0.1 * std::sin(2.0 * i + 1.0);
  }
  Eigen::MatrixXd jac = Eigen::MatrixXd::Zero(6, n);
  Eigen::VectorXd x(n);
  const int m = planar ? 2 : 6;
  Eigen::MatrixXd jt(m, n), minv_jt(n, m), lambda_inv(m, m), lambda(m, m);
  auto report = [](const char* name, double ns) { std::printf("%s %.1f\n", name, ns); };
  volatile double sink = 0;
  report("crba", best_ns(repeats, calls, [&] {
           pin::crba(model, data, q);
           sink = data.M(0, 0);
         }));
  report("rnea", best_ns(repeats, calls, [&] {
           pin::rnea(model, data, q, qd, qdd);
           sink = data.tau[0];
         }));
  report("jacobian", best_ns(repeats, calls, [&] {
           pin::computeFrameJacobian(model, data, q, frame, pin::LOCAL_WORLD_ALIGNED, jac);
           sink = jac(0, 0);
         }));
  const Eigen::VectorXd zero = Eigen::VectorXd::Zero(n);
  report("jdot_qdot", best_ns(repeats, calls, [&] {
           pin::forwardKinematics(model, data, q, qd, zero);
           sink = pin::getFrameClassicalAcceleration(model, data, frame, pin::LOCAL_WORLD_ALIGNED).linear()[0];
         }));
  pin::crba(model, data, q);
  data.M.triangularView<Eigen::StrictlyLower>() = data.M.transpose().triangularView<Eigen::StrictlyLower>();
  report("cholesky", best_ns(repeats, calls, [&] {
           pin::cholesky::decompose(model, data);
           x = qdd;
           pin::cholesky::solve(model, data, x);
           sink = x[0];
         }));
  report("set", best_ns(repeats, calls, [&] {
           pin::crba(model, data, q);
           pin::rnea(model, data, q, qd, qdd);
           pin::computeJointJacobians(model, data, q);
           pin::getFrameJacobian(model, data, frame, pin::LOCAL_WORLD_ALIGNED, jac);
           pin::cholesky::decompose(model, data);
           sink = data.U(0, 0) + jac(0, 0);
         }));
  // the equivalent of TaskTerms::update: M, its factor, C q̇ + g, g, J, J̇q̇, M⁻¹Jᵀ and Λ = (J M⁻¹ Jᵀ)⁻¹
  report("terms", best_ns(repeats, calls, [&] {
           pin::crba(model, data, q);
           pin::cholesky::decompose(model, data);
           pin::nonLinearEffects(model, data, q, qd);
           pin::computeGeneralizedGravity(model, data, q);
           pin::computeJointJacobians(model, data, q);
           pin::getFrameJacobian(model, data, frame, pin::LOCAL_WORLD_ALIGNED, jac);
           pin::forwardKinematics(model, data, q, qd, zero);
           sink = pin::getFrameClassicalAcceleration(model, data, frame, pin::LOCAL_WORLD_ALIGNED).linear()[0];
           jt = jac.topRows(m);
           minv_jt = jt.transpose();
           pin::cholesky::solve(model, data, minv_jt);
           lambda_inv.noalias() = jt * minv_jt;
           lambda = lambda_inv.llt().solve(Eigen::MatrixXd::Identity(m, m));
           sink = lambda(0, 0);
         }));
  (void)sink;
  return 0;
}
