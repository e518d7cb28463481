#include "libshape/runtime/reprojection.h"
#include "libshape/core/car_keypoints.h"

#include <cmath>
#include <string>
#include <vector>

#include "libshape/core/error.h"

namespace shape {

namespace {

Eigen::Matrix3d skew(const Eigen::Vector3d& w) {
  Eigen::Matrix3d S;
  S << 0, -w.z(), w.y(), w.z(), 0, -w.x(), -w.y(), w.x(), 0;
  return S;
}

}  // namespace

void project_batch(const Eigen::Ref<const RowMatrixXd>& points, const Eigen::Ref<const RowMatrixXd>& poses,
                   const Intrinsics& K, Eigen::Ref<RowMatrixXd> out) {
  if (points.cols() % 3 != 0 || poses.cols() != 6 || poses.rows() != points.rows())
    throw Error("projection: expected points N×3m and poses N×6, got " + std::to_string(points.rows()) + "×" +
                std::to_string(points.cols()) + " and " + std::to_string(poses.rows()) + "×" +
                std::to_string(poses.cols()));
  const Eigen::Index m = points.cols() / 3;
  if (out.rows() != points.rows() || out.cols() != 2 * m)
    throw Error("projection: output must be " + std::to_string(points.rows()) + "×" + std::to_string(2 * m));
  for (Eigen::Index i = 0; i < points.rows(); ++i) {
    const CarPose pose =
        CarPose::from_array({poses(i, 0), poses(i, 1), poses(i, 2), poses(i, 3), poses(i, 4), poses(i, 5)});
    const Eigen::MatrixXd uvz =
        project_posed(Eigen::Map<const RowMatrixXd>(points.row(i).data(), m, 3), pose, K);
    Eigen::Map<RowMatrixXd>(out.row(i).data(), m, 2) = uvz.leftCols(2);
  }
}

ProjectionJacobian project_with_jacobian(const Eigen::MatrixXd& P, const CarPose& pose, const Intrinsics& K) {
  const Eigen::MatrixXd uvz = project_posed(P, pose, K);
  const Eigen::MatrixXd C = pose_to_camera(P, pose);
  const Eigen::Matrix3d M = pose_model_to_camera(pose);
  // R = Rz·Ry·Rx, each factor's derivative is the factor times its axis generator.
  const Eigen::Matrix3d Rx = pose_rotation(pose.roll, 0, 0), Ry = pose_rotation(0, pose.pitch, 0),
                        Rz = pose_rotation(0, 0, pose.yaw);
  const Eigen::Matrix3d D = Eigen::Vector3d(-1, -1, 1).asDiagonal();
  const Eigen::Matrix3d dR[3] = {Rz * Ry * Rx * skew(Eigen::Vector3d::UnitX()) * D,
                                 Rz * Ry * skew(Eigen::Vector3d::UnitY()) * Rx * D,
                                 skew(Eigen::Vector3d::UnitZ()) * Rz * Ry * Rx * D};
  const Eigen::Index m = P.rows();
  ProjectionJacobian J;
  J.uv = uvz.leftCols(2);
  J.d_points.resize(2 * m, 3);
  J.d_translation.resize(2 * m, 3);
  J.d_rotation.resize(2 * m, 3);
  for (Eigen::Index i = 0; i < m; ++i) {
    const double X = C(i, 0), Y = C(i, 1), Z = C(i, 2);
    if (!(Z > 0))
      throw Error("projection: point " + std::to_string(i) + " is at or behind the camera (Z = " +
                  std::to_string(Z) + "), where the projection has no derivative");
    Eigen::Matrix<double, 2, 3> Jc;
    Jc << K.fx / Z, 0, -K.fx * X / (Z * Z), 0, K.fy / Z, -K.fy * Y / (Z * Z);
    J.d_translation.middleRows(2 * i, 2) = Jc;
    J.d_points.middleRows(2 * i, 2) = Jc * M;
    const Eigen::Vector3d p = P.row(i).transpose();
    for (int a = 0; a < 3; ++a) J.d_rotation.block(2 * i, a, 2, 1) = Jc * (dR[a] * p);
  }
  return J;
}

void project_backward_batch(const Eigen::Ref<const RowMatrixXd>& points,
                            const Eigen::Ref<const RowMatrixXd>& poses, const Intrinsics& K,
                            const Eigen::Ref<const RowMatrixXd>& grad, Eigen::Ref<RowMatrixXd> d_points,
                            Eigen::Ref<RowMatrixXd> d_poses) {
  const Eigen::Index N = points.rows(), m = points.cols() / 3;
  if (points.cols() % 3 != 0 || poses.rows() != N || poses.cols() != 6 || grad.rows() != N ||
      grad.cols() != 2 * m || d_points.rows() != N || d_points.cols() != 3 * m || d_poses.rows() != N ||
      d_poses.cols() != 6)
    throw Error(
        "projection backward: expected points N×3m, poses N×6, the gradient N×2m and outputs N×3m and "
        "N×6, got points " +
        std::to_string(N) + "×" + std::to_string(points.cols()) + " and the gradient " +
        std::to_string(grad.rows()) + "×" + std::to_string(grad.cols()));
  std::vector<Eigen::Index> used;
  for (Eigen::Index i = 0; i < N; ++i) {
    used.clear();
    for (Eigen::Index j = 0; j < m; ++j)
      if (grad(i, 2 * j) != 0 || grad(i, 2 * j + 1) != 0) used.push_back(j);
    d_points.row(i).setZero();
    d_poses.row(i).setZero();
    if (used.empty()) continue;
    Eigen::MatrixXd P(used.size(), 3);
    Eigen::VectorXd g(2 * used.size());
    for (std::size_t r = 0; r < used.size(); ++r) {
      P.row(r) = points.row(i).segment<3>(3 * used[r]);
      g.segment<2>(2 * r) = grad.row(i).segment<2>(2 * used[r]).transpose();
    }
    const ProjectionJacobian J = project_with_jacobian(
        P,
        CarPose::from_array({poses(i, 0), poses(i, 1), poses(i, 2), poses(i, 3), poses(i, 4), poses(i, 5)}),
        K);
    d_poses.row(i).head<3>() = (J.d_rotation.transpose() * g).transpose();
    d_poses.row(i).tail<3>() = (J.d_translation.transpose() * g).transpose();
    for (std::size_t r = 0; r < used.size(); ++r)
      d_points.row(i).segment<3>(3 * used[r]) =
          g.segment<2>(2 * r).transpose() * J.d_points.middleRows<2>(2 * r);
  }
}

double reprojection_loss(const Eigen::MatrixXd& uv, const Eigen::MatrixXd& keypoints) {
  if (uv.cols() != 2 || keypoints.cols() != 3 || uv.rows() != keypoints.rows())
    throw Error("reprojection loss: expected projections m×2 and keypoints m×3 (u, v, visibility), got " +
                std::to_string(uv.rows()) + "×" + std::to_string(uv.cols()) + " and " +
                std::to_string(keypoints.rows()) + "×" + std::to_string(keypoints.cols()));
  double loss = 0;
  for (Eigen::Index j = 0; j < uv.rows(); ++j) {
    if (!(keypoints(j, 2) > 0)) continue;
    if (!uv.row(j).allFinite())
      throw Error("reprojection loss: keypoint " + std::to_string(j) +
                  " is labelled but its landmark does not "
                  "project (at or behind the camera)");
    loss += (uv.row(j) - keypoints.row(j).head<2>()).squaredNorm();
  }
  return loss;
}

ReprojectionGradient reprojection_gradient(const ShapeBasis& basis, const Eigen::VectorXd& probs,
                                           const Eigen::VectorXd& coeffs, const CarPose& pose,
                                           const Intrinsics& K, const Eigen::MatrixXd& keypoints) {
  if (keypoints.rows() != kNumCarKeypoints || keypoints.cols() != 3)
    throw Error("reprojection gradient: keypoints must be " + std::to_string(kNumCarKeypoints) +
                "×3 (u, v, visibility), got " + std::to_string(keypoints.rows()) + "×" +
                std::to_string(keypoints.cols()));
  const Eigen::MatrixXd L = basis.blend_landmarks(probs, coeffs);
  std::vector<int> vis;
  for (int j = 0; j < kNumCarKeypoints; ++j)
    if (keypoints(j, 2) > 0) vis.push_back(j);
  Eigen::MatrixXd P(vis.size(), 3);
  for (std::size_t i = 0; i < vis.size(); ++i) P.row(i) = L.row(vis[i]);

  ReprojectionGradient g;
  g.visible = static_cast<int>(vis.size());
  g.d_translation.setZero();
  g.d_rotation.setZero();
  Eigen::VectorXd dL = Eigen::VectorXd::Zero(3 * kNumCarKeypoints);  // dE / d(landmark j, axis a) at 3j + a
  if (!vis.empty()) {
    const ProjectionJacobian J = project_with_jacobian(P, pose, K);
    for (std::size_t i = 0; i < vis.size(); ++i) {
      const Eigen::Vector2d r = J.uv.row(i).transpose() - keypoints.row(vis[i]).head<2>().transpose();
      g.loss += r.squaredNorm();
      const Eigen::Vector2d dr = 2 * r;
      g.d_translation += J.d_translation.middleRows(2 * i, 2).transpose() * dr;
      g.d_rotation += J.d_rotation.middleRows(2 * i, 2).transpose() * dr;
      dL.segment<3>(3 * vis[i]) = J.d_points.middleRows(2 * i, 2).transpose() * dr;
    }
  }
  const BlendJacobian LJ = basis.landmark_jacobian(probs, coeffs);
  g.d_probs = LJ.d_probs.transpose() * dL;
  g.d_coeffs = LJ.d_coeffs.transpose() * dL;
  return g;
}

}  // namespace shape
