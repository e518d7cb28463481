// Python bindings of libshape/runtime: `import shapekit; b = shapekit.ShapeBasis("bundle/");
// V = b.blend(p, c); L = b.landmarks(V)`.
//
// Arrays: float64 C-contiguous numpy arrays pass straight through (others are converted once); results are
// allocated as numpy arrays and written in place. One car or a batch by the leading axis: p (K,) or (N, K),
// c (C,) or (N, C), V (n, 3) or (N, n, 3), poses (6,) or (N, 6) as [roll, pitch, yaw, tx, ty, tz],
// intrinsics (fx, fy, cx, cy). shape::Error surfaces as shapekit.Error (a ValueError).
#include <optional>

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "libshape/core/car_keypoints.h"
#include "libshape/core/error.h"
#include "libshape/core/version.h"
#include "libshape/fit/coefficient_prior.h"
#include "libshape/fit/fit_car.h"
#include "libshape/runtime/reprojection.h"
#include "libshape/runtime/scene_terms.h"
#include "libshape/runtime/shape_basis.h"

namespace py = pybind11;
using shape::RowMatrixXd;

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
using ConstMap = Eigen::Map<const RowMatrixXd>;
using Map = Eigen::Map<RowMatrixXd>;

// The array as rows × cols, where rows is the product of its leading axes (or 1).
ConstMap as_rows(const Array& a, py::ssize_t cols) {
  const py::ssize_t rows = cols == 0 ? 0 : a.size() / cols;
  return ConstMap(a.data(), rows, cols);
}

// A batch is the array with one axis more than a single item has.
bool is_batch(const Array& a, int single_ndim, const char* what) {
  if (a.ndim() == single_ndim) return false;
  if (a.ndim() == single_ndim + 1) return true;
  throw shape::Error(std::string(what) + ": expected " + std::to_string(single_ndim) + " or " +
                     std::to_string(single_ndim + 1) + " axes, got " + std::to_string(a.ndim()));
}

void require_shape(const Array& a, int axis, py::ssize_t size, const char* what) {
  if (a.shape(axis) != size)
    throw shape::Error(std::string(what) + ": axis " + std::to_string(axis) + " must have size " +
                       std::to_string(size) + ", got " + std::to_string(a.shape(axis)));
}

shape::Intrinsics intrinsics_of(const Array& k) {
  if (k.ndim() != 1 || k.size() != 4) throw shape::Error("intrinsics: expected (fx, fy, cx, cy)");
  shape::Intrinsics K;
  K.fx = k.at(0);
  K.fy = k.at(1);
  K.cx = k.at(2);
  K.cy = k.at(3);
  return K;
}

shape::CarPose pose_of(const Array& p) {
  if (p.ndim() != 1 || p.size() != 6) throw shape::Error("pose: expected [roll, pitch, yaw, tx, ty, tz]");
  return shape::CarPose::from_array({p.at(0), p.at(1), p.at(2), p.at(3), p.at(4), p.at(5)});
}

Eigen::VectorXd vector_of(const Array& a, py::ssize_t size, const char* what) {
  if (a.ndim() != 1 || a.size() != size)
    throw shape::Error(std::string(what) + ": expected a vector of " + std::to_string(size));
  return Eigen::Map<const Eigen::VectorXd>(a.data(), size);
}

Eigen::MatrixXd matrix_of(const Array& a, py::ssize_t cols, const char* what) {
  if (a.ndim() != 2 || a.shape(1) != cols)
    throw shape::Error(std::string(what) + ": expected an (m, " + std::to_string(cols) + ") array");
  return as_rows(a, cols);
}

py::array_t<double> blend(const shape::ShapeBasis& b, const Array& p, const Array& c) {
  const bool batch = is_batch(p, 1, "probabilities");
  if (is_batch(c, 1, "coefficients") != batch)
    throw shape::Error("blend: probabilities and coefficients must both be single or both batched");
  const py::ssize_t N = batch ? p.shape(0) : 1, n = b.num_vertices();
  require_shape(p, batch ? 1 : 0, b.num_clusters(), "probabilities");
  require_shape(c, batch ? 1 : 0, b.num_components(), "coefficients");
  if (batch) require_shape(c, 0, N, "coefficients");
  py::array_t<double> out =
      batch ? py::array_t<double>({N, n, py::ssize_t(3)}) : py::array_t<double>({n, py::ssize_t(3)});
  const ConstMap P = as_rows(p, b.num_clusters()), C = as_rows(c, b.num_components());
  Map V(out.mutable_data(), N, 3 * n);
  {
    py::gil_scoped_release release;
    b.blend_batch(P, C, V);
  }
  return out;
}

py::array_t<double> landmarks(const shape::ShapeBasis& b, const Array& v) {
  const bool batch = is_batch(v, 2, "meshes");
  const py::ssize_t N = batch ? v.shape(0) : 1;
  require_shape(v, batch ? 1 : 0, b.num_vertices(), "meshes");
  require_shape(v, batch ? 2 : 1, 3, "meshes");
  py::array_t<double> out =
      batch ? py::array_t<double>({N, py::ssize_t(shape::kNumCarKeypoints), py::ssize_t(3)})
            : py::array_t<double>({py::ssize_t(shape::kNumCarKeypoints), py::ssize_t(3)});
  Map L(out.mutable_data(), N, 3 * shape::kNumCarKeypoints);
  b.landmarks_batch(as_rows(v, 3 * b.num_vertices()), L);
  return out;
}

py::array_t<double> project(const Array& points, const Array& poses, const Array& intrinsics) {
  const bool batch = is_batch(points, 2, "points");
  if (is_batch(poses, 1, "poses") != batch)
    throw shape::Error("project: points and poses must both be single or both batched");
  const py::ssize_t N = batch ? points.shape(0) : 1, m = points.shape(batch ? 1 : 0);
  require_shape(points, batch ? 2 : 1, 3, "points");
  require_shape(poses, batch ? 1 : 0, 6, "poses");
  if (batch) require_shape(poses, 0, N, "poses");
  const shape::Intrinsics K = intrinsics_of(intrinsics);
  py::array_t<double> out =
      batch ? py::array_t<double>({N, m, py::ssize_t(2)}) : py::array_t<double>({m, py::ssize_t(2)});
  Map UV(out.mutable_data(), N, 2 * m);
  shape::project_batch(as_rows(points, 3 * m), as_rows(poses, 6), K, UV);
  return out;
}

}  // namespace

// python/shapekit_gradients.cpp: the batched backward calls shapekit.torch uses.
void bind_gradients(py::module_& m);

// The extension shapekit._core; python/shapekit/__init__.py re-exports it as `shapekit`.
PYBIND11_MODULE(_core, m) {
  m.doc() = "shapekit runtime: GSNet's shape space (blend, landmarks, projection, losses, Jacobians)";
  m.attr("__version__") = SHAPEKIT_VERSION;
  // shapekit.Error carries shape::Error's message. A message may quote bytes that are not UTF-8 (a file
  // name, a corrupt file's content); pybind11's default translation then raises with an empty message, so
  // such bytes are kept as \xNN escapes.
  static py::exception<shape::Error> error_type(m, "Error", PyExc_ValueError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const shape::Error& e) {
      const std::string what = e.what();
      PyObject* text =
          PyUnicode_DecodeUTF8(what.data(), static_cast<Py_ssize_t>(what.size()), "backslashreplace");
      if (!text) {
        PyErr_Clear();
        text = PyUnicode_FromString("shapekit error (message could not be decoded)");
      }
      PyErr_SetObject(error_type.ptr(), text);
      Py_XDECREF(text);
    }
  });

  py::class_<shape::ShapeBasis>(m, "ShapeBasis")
      .def(
          py::init([](const std::string& dir, double scale, const std::string& landmarks) {
            shape::ShapeBasisOptions o;
            o.scale = scale;
            if (landmarks == "surface_point")
              o.landmarks = shape::LandmarkKind::SurfacePoint;
            else if (landmarks != "vertex")
              throw shape::Error("landmarks must be 'vertex' or 'surface_point', got '" + landmarks + "'");
            return shape::ShapeBasis::load(dir, o);
          }),
          py::arg("bundle"), py::arg("scale") = 1.0, py::arg("landmarks") = "vertex",
          "Loads a shape bundle folder (GSNet's release: scale=1/0.35 for metres); landmarks='surface_point' "
          "takes each landmark as its surface point (kpts_mapping/surface_points.json) instead of its "
          "vertex.")
      .def_property_readonly("landmark_kind",
                             [](const shape::ShapeBasis& b) {
                               return b.landmark_kind() == shape::LandmarkKind::SurfacePoint ? "surface_point"
                                                                                             : "vertex";
                             })
      .def_property_readonly(
          "landmark_map", [](const shape::ShapeBasis& b) { return Eigen::MatrixXd(b.landmark_map()); },
          "(66, n) dense float64 L, landmarks = L @ V (a vertex row is one 1, a surface point's three "
          "weights)")
      .def_property_readonly("num_clusters", &shape::ShapeBasis::num_clusters)
      .def_property_readonly("num_vertices", &shape::ShapeBasis::num_vertices)
      .def_property_readonly("num_components", &shape::ShapeBasis::num_components)
      .def_property_readonly("components",
                             [](const shape::ShapeBasis& b) {
                               std::vector<int> n;
                               for (int k = 0; k < b.num_clusters(); ++k) n.push_back(b.components(k));
                               return n;
                             })
      .def_property_readonly("component_offsets",
                             [](const shape::ShapeBasis& b) {
                               std::vector<int> o;
                               for (int k = 0; k < b.num_clusters(); ++k) o.push_back(b.component_offset(k));
                               return o;
                             })
      .def_property_readonly("scale", &shape::ShapeBasis::scale)
      .def_property_readonly("faces", &shape::ShapeBasis::faces)
      .def_property_readonly("landmark_ids", &shape::ShapeBasis::landmark_ids)
      .def_property_readonly("keypoint_names", &shape::ShapeBasis::keypoint_names,
                             "The 66 keypoint names (list of str)")
      .def_property_readonly("flip_pairs", &shape::ShapeBasis::flip_pairs,
                             "Left/right keypoint pairs [(a, b), ...], a < b (empty without keypoints.json)")
      .def_property_readonly("landmark_confidence", &shape::ShapeBasis::landmark_confidence,
                             "Per-landmark confidence in [0, 1], (66,) (empty without keypoints.json)")
      .def_property_readonly("mirror_map", &shape::ShapeBasis::mirror_map,
                             "Vertex i's mirror image, (n,) int (empty when the template has none)")
      .def_property_readonly("wheel_regions",
                             [](const shape::ShapeBasis& b) {
                               std::vector<std::vector<int>> r(b.wheel_regions().vertices.begin(),
                                                               b.wheel_regions().vertices.end());
                               return r;
                             })
      .def_property_readonly("wheel_radius",
                             [](const shape::ShapeBasis& b) { return b.wheel_regions().radius; })
      .def("blend", &blend, py::arg("probs"), py::arg("coeffs"),
           "V = scale · Σ_k p_k (mean_k + c_k B_k): (n, 3), or (N, n, 3) for (N, K) and (N, C) inputs.")
      .def("landmarks", &landmarks, py::arg("vertices"), "The 66 landmarks L @ V: (66, 3) or (N, 66, 3).")
      .def(
          "blend_landmarks",
          [](const shape::ShapeBasis& b, const Array& p, const Array& c) {
            return b.blend_landmarks(vector_of(p, b.num_clusters(), "probabilities"),
                                     vector_of(c, b.num_components(), "coefficients"));
          },
          py::arg("probs"), py::arg("coeffs"), "The 66 landmarks of the blend without the dense mesh.")
      .def(
          "blend_jacobian",
          [](const shape::ShapeBasis& b, const Array& p, const Array& c) {
            const auto J = b.blend_jacobian(vector_of(p, b.num_clusters(), "probabilities"),
                                            vector_of(c, b.num_components(), "coefficients"));
            return py::make_tuple(J.d_probs, J.d_coeffs);
          },
          py::arg("probs"), py::arg("coeffs"), "(dV/dp (3n, K), dV/dc (3n, C)), rows 3i + axis.")
      .def(
          "reprojection_gradient",
          [](const shape::ShapeBasis& b, const Array& p, const Array& c, const Array& pose, const Array& K,
             const Array& keypoints) {
            const auto g =
                shape::reprojection_gradient(b, vector_of(p, b.num_clusters(), "probabilities"),
                                             vector_of(c, b.num_components(), "coefficients"), pose_of(pose),
                                             intrinsics_of(K), matrix_of(keypoints, 3, "keypoints"));
            py::dict d;
            d["loss"] = g.loss;
            d["visible"] = g.visible;
            d["d_probs"] = g.d_probs;
            d["d_coeffs"] = g.d_coeffs;
            d["d_translation"] = g.d_translation;
            d["d_rotation"] = g.d_rotation;
            return d;
          },
          py::arg("probs"), py::arg("coeffs"), py::arg("pose"), py::arg("intrinsics"), py::arg("keypoints"),
          "GSNet's reprojection loss of the car against its 66×3 (u, v, visibility) keypoints, with "
          "gradients.")
      .def(
          "wheel_centroids",
          [](const shape::ShapeBasis& b, const Array& v) {
            return shape::wheel_centroids(matrix_of(v, 3, "vertices"), b.wheel_regions());
          },
          py::arg("vertices"),
          "Centroids of the four wheel regions (left front, left rear, right rear, right front).")
      .def(
          "wheel_plane_distance",
          [](const shape::ShapeBasis& b, const Array& v) {
            const auto r = shape::wheel_plane_distance(matrix_of(v, 3, "vertices"), b.wheel_regions());
            return py::make_tuple(r.distance, r.gradient);
          },
          py::arg("vertices"), "Intra-instance term: (distance, d/d wheel centroids (4, 3)).");

  m.def("project", &project, py::arg("points"), py::arg("pose"), py::arg("intrinsics"),
        "ApolloCar3D projection: points (m, 3) or (N, m, 3) → (u, v) (m, 2) or (N, m, 2); NaN behind the "
        "camera.");
  m.def(
      "project_jacobian",
      [](const Array& points, const Array& pose, const Array& K) {
        const auto J =
            shape::project_with_jacobian(matrix_of(points, 3, "points"), pose_of(pose), intrinsics_of(K));
        py::dict d;
        d["uv"] = J.uv;
        d["d_points"] = J.d_points;
        d["d_translation"] = J.d_translation;
        d["d_rotation"] = J.d_rotation;
        return d;
      },
      py::arg("points"), py::arg("pose"), py::arg("intrinsics"),
      "Projection with d(u, v)/d(points, translation, rotation), rows 2i (u) and 2i + 1 (v).");
  m.def(
      "reprojection_loss",
      [](const Array& uv, const Array& keypoints) {
        return shape::reprojection_loss(matrix_of(uv, 2, "uv"), matrix_of(keypoints, 3, "keypoints"));
      },
      py::arg("uv"), py::arg("keypoints"), "Σ over visible keypoints of the squared pixel error.");
  m.def(
      "plane_distance",
      [](const Array& points) {
        const Eigen::MatrixXd P = matrix_of(points, 3, "points");
        if (P.rows() != 4) throw shape::Error("plane_distance: expected four points (4, 3)");
        const auto r = shape::plane_distance(P);
        return py::make_tuple(r.distance, r.gradient);
      },
      py::arg("points"),
      "Inter-instance term: distance of the 4th point from the plane through the first three, with its "
      "gradient.");
  bind_gradients(m);

  // ShapeBasis.fit: libshape/fit/fit_car.h on one car (added to the class defined above).
  auto basis_class = py::reinterpret_borrow<py::class_<shape::ShapeBasis>>(m.attr("ShapeBasis"));
  basis_class.def(
      "fit",
      [](const shape::ShapeBasis& b, const Array& keypoints, const Array& K, const Array& coefficient_std,
         const std::string& shape_mode, double keypoint_sigma, double robust_scale, double coefficient_prior,
         int max_hypotheses, std::optional<std::vector<double>> ground_plane) {
        const Eigen::MatrixXd kp = matrix_of(keypoints, 3, "keypoints");
        Eigen::VectorXd stds = coefficient_std.ndim() == 0 || coefficient_std.size() == 1
                                   ? Eigen::VectorXd::Constant(b.num_components(), coefficient_std.data()[0])
                                   : vector_of(coefficient_std, b.num_components(), "coefficient_std");
        shape::FitOptions o;
        if (shape_mode != "full" && shape_mode != "mean")
          throw shape::Error("fit: shape must be 'full' or 'mean'");
        o.shape = shape_mode == "full" ? shape::FitShape::Full : shape::FitShape::MeanOnly;
        o.keypoint_sigma_px = keypoint_sigma;
        o.robust_scale = robust_scale;
        o.coefficient_prior = coefficient_prior;
        o.max_hypotheses = max_hypotheses;
        if (ground_plane) {
          if (ground_plane->size() != 4) throw shape::Error("fit: ground_plane must be (nx, ny, nz, d)");
          const Eigen::Vector3d n((*ground_plane)[0], (*ground_plane)[1], (*ground_plane)[2]);
          o.ground = shape::GroundPlane{n.normalized(), (*ground_plane)[3] / n.norm()};
        }
        shape::CarFit f;
        {
          py::gil_scoped_release release;
          f = shape::fit_car(b, stds, kp, intrinsics_of(K), o);
        }
        py::dict d;
        d["fitted"] = f.fitted;
        d["visible"] = f.visible;
        if (!f.fitted) {
          d["reason"] = f.reason;
          return d;
        }
        d["pose"] = std::vector<double>{f.pose.roll,  f.pose.pitch, f.pose.yaw,
                                        f.pose.t.x(), f.pose.t.y(), f.pose.t.z()};
        d["probabilities"] = f.probs;
        d["coefficients"] = f.coeffs;
        d["initial_cost"] = f.initial_cost;
        d["final_cost"] = f.final_cost;
        d["iterations"] = f.iterations;
        d["converged"] = f.converged;
        d["inliers"] = f.inliers;
        d["inlier_rms_px"] = f.inlier_rms_px;
        d["median_error_px"] = f.median_error_px;
        d["hypotheses"] = f.hypotheses;
        d["solve_seconds"] = f.solve_seconds;
        return d;
      },
      py::arg("keypoints"), py::arg("intrinsics"), py::arg("coefficient_std"), py::arg("shape") = "full",
      py::arg("keypoint_sigma") = 10.0, py::arg("robust_scale") = 2.0, py::arg("coefficient_prior") = 1.0,
      py::arg("max_hypotheses") = 3, py::arg("ground_plane") = py::none(),
      "Fits pose [roll, pitch, yaw, tx, ty, tz], probabilities and coefficients to one car's (66, 3) "
      "keypoints (u, v, visibility) by robust least squares from a PnP start; the annotated pose is never "
      "used. coefficient_std: (C,) or one number (shapekit.coefficient_std reads basis.json). Returns a dict "
      "(fitted, reason when not, pose, probabilities, coefficients, costs, inliers, ...).");
  m.def(
      "coefficient_std",
      [](const std::string& bundle, const shape::ShapeBasis& b) { return shape::coefficient_std(bundle, b); },
      py::arg("bundle"), py::arg("basis"), "The shape prior's per-coefficient std from bundle/basis.json.");
}
