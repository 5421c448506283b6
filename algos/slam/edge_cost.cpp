// The cost of one edge: g2o's edge error with its Jacobians, the plain chi2 of a graph and the
// robust kernels (Huber, Cauchy, DCS) the optimiser weights loop closures with.
#include <Eigen/Core>
#include <cmath>

#include "algos/slam/optimizer.hpp"
#include "hal/support/deterministic_math.hpp"

namespace sae::algos::slam {

void edge_error(const Pose2& xi, const Pose2& xj, const Pose2& z, Eigen::Vector3d* error,
                Eigen::Matrix3d* jacobian_i, Eigen::Matrix3d* jacobian_j) {
  const auto [ci, si] = sae::cos_sin(xi.yaw);
  const auto [cz, sz] = sae::cos_sin(z.yaw);
  const double dx = xj.x - xi.x, dy = xj.y - xi.y;
  // q = Ri^T (tj - ti): position of j in the frame of i.
  const double qx = ci * dx + si * dy;
  const double qy = -si * dx + ci * dy;
  const double ux = qx - z.x, uy = qy - z.y;
  (*error)(0) = cz * ux + sz * uy;
  (*error)(1) = -sz * ux + cz * uy;
  (*error)(2) = wrap_angle(xj.yaw - xi.yaw - z.yaw);
  if (jacobian_i == nullptr || jacobian_j == nullptr) return;
  // (Ri Rz)^T = [[c, s], [-s, c]] with c, s of (thi + thz), expanded to avoid another cos/sin.
  const double c = ci * cz - si * sz, s = si * cz + ci * sz;
  // d q / d thi = [qy, -qx]; rotate by Rz^T.
  const double dqx = qy, dqy = -qx;
  *jacobian_i << -c, -s, cz * dqx + sz * dqy,  //
      s, -c, -sz * dqx + cz * dqy,             //
      0.0, 0.0, -1.0;
  *jacobian_j << c, s, 0.0,  //
      -s, c, 0.0,            //
      0.0, 0.0, 1.0;
}

double chi2(const PoseGraph& graph) {
  double total = 0.0;
  Eigen::Vector3d e;
  for (std::size_t k = 0; k < graph.edge_count(); ++k) {
    const PoseEdge& edge = graph.edge(k);
    edge_error(graph.pose(static_cast<std::size_t>(edge.from)),
               graph.pose(static_cast<std::size_t>(edge.to)), edge.measurement, &e, nullptr,
               nullptr);
    total += e.dot(edge.information * e);
  }
  return total;
}

void robust_rho(RobustKernel kernel, const OptimizerOptions& options, double s, double* rho,
                double* weight) {
  switch (kernel) {
    case RobustKernel::none:
      break;
    case RobustKernel::huber: {
      const double d = options.huber_delta;
      if (s > d * d) {
        const double root = std::sqrt(s);
        *rho = 2.0 * d * root - d * d;
        *weight = d / root;
        return;
      }
      break;
    }
    case RobustKernel::cauchy: {
      const double c2 = options.cauchy_scale * options.cauchy_scale;
      *rho = c2 * sae::log1p(s / c2);
      *weight = 1.0 / (1.0 + s / c2);
      return;
    }
    case RobustKernel::dcs: {
      // Dynamic covariance scaling (Agarwal et al. 2013) in g2o's form: scale^2 weighting with
      // scale = min(1, 2 phi / (phi + s)).
      const double phi = options.dcs_phi;
      if (s > phi) {
        *rho = phi * (3.0 * s - phi) / (phi + s);
        *weight = 4.0 * phi * phi / ((phi + s) * (phi + s));
        return;
      }
      break;
    }
  }
  *rho = s;
  *weight = 1.0;
}

}  // namespace sae::algos::slam
