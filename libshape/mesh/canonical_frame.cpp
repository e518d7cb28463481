#include "libshape/mesh/canonical_frame.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <optional>
#include <vector>

#include <Eigen/Geometry>

#include "libshape/core/error.h"
#include "libshape/mesh/sagittal_plane.h"
#include "libshape/mesh/sample_surface.h"

namespace shape {
namespace {

constexpr const char* kAxisNames = "xyz";
// Below this margin between the best and the second-best ground score the up detection is not trusted.
constexpr double kAmbiguousMargin = 0.05;

// The mirror-symmetry rule of the length axis: a horizontal axis counts as one the CAD is mirror-symmetric
// across when, about the best of 21 planes perpendicular to it over the box centre ± 15 % of the extent
// (mesh/sagittal_plane.h, mirror_planes_across, kSymmetrySamples samples), the robust mirror distance is at most kSymmetricAsymmetry
// × the model's size and at most kSymmetricFarShare of the surface has no mirror image within 1 % of the
// size. Measured (docs/conversion.md, "Canonical frame and units"): across the width of the 79 ApolloCar3D
// cars at most 0.0016 / 4.8 %, across their length at least 0.0041 / 23 %; the procedural aircraft 0 / 0
// across its span, 0.0089 / 32 % across its fuselage.
constexpr double kSymmetricAsymmetry = 0.0025;
constexpr double kSymmetricFarShare = 0.1;
constexpr int kSymmetrySamples = 500;

// Bounding box of the vertices some face uses.
void referenced_bounds(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, Eigen::Vector3d& lo,
                       Eigen::Vector3d& hi, const std::string& what) {
  if (V.cols() != 3 || F.cols() != 3 || F.rows() == 0 || V.rows() == 0)
    throw Error("'" + what + "': canonical frame: the mesh is empty");
  lo.setConstant(INFINITY);
  hi.setConstant(-INFINITY);
  for (Eigen::Index f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector3d p = V.row(F(f, k));
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
}

std::string format_double(double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.4g", x);
  return buf;
}

}  // namespace

std::string AxisDirection::str() const { return std::string(sign > 0 ? "+" : "-") + kAxisNames[axis]; }

Eigen::Vector3d AxisDirection::vector() const {
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  v[axis] = sign;
  return v;
}

AxisDirection parse_axis(const std::string& text, const std::string& what) {
  std::string t;
  for (char c : text) t += static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  AxisDirection d;
  if (t.size() == 2 && (t[0] == '+' || t[0] == '-')) {
    d.sign = t[0] == '+' ? 1 : -1;
    t = t.substr(1);
  }
  if (t.size() != 1 || t[0] < 'x' || t[0] > 'z')
    throw Error(what + ": bad axis '" + text + "' (expected +x, -x, +y, -y, +z or -z)");
  d.axis = t[0] - 'x';
  return d;
}

double unit_to_metres(const std::string& unit, const std::string& what) {
  if (unit == "m") return 1.0;
  if (unit == "cm") return 0.01;
  if (unit == "mm") return 0.001;
  if (unit == "in") return 0.0254;
  if (unit == "ft") return 0.3048;
  throw Error(what + ": bad unit '" + unit + "' (expected m, cm, mm, in or ft)");
}

void check_frame_options(const FrameOptions& o, const std::string& what) {
  std::optional<AxisDirection> up, front;
  if (!o.up.empty()) up = parse_axis(o.up, what + ": --up");
  if (!o.front.empty()) front = parse_axis(o.front, what + ": --front");
  if (up && front && up->axis == front->axis)
    throw Error(what + ": --up " + o.up + " and --front " + o.front + " are on the same axis");
  if (!o.unit.empty()) unit_to_metres(o.unit, what + ": --unit");
  if (o.length != 0 && !(o.length > 0 && std::isfinite(o.length)))
    throw Error(what + ": --length must be positive and finite, got " + format_double(o.length));
  if (!o.unit.empty() && o.length != 0) throw Error(what + ": give --unit or --length, not both");
}

UpDetection detect_up(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, int length_axis,
                      const std::string& what) {
  if (length_axis < 0 || length_axis > 2)
    throw Error("'" + what + "': detect_up: length axis " + std::to_string(length_axis) + " out of range");
  SurfaceSamples s;
  try {
    s = sample_surface(V, F, 20000, 0x5eed);
  } catch (const Error& e) {
    throw Error("'" + what + "': cannot detect the up axis: " + e.what());
  }
  const Eigen::RowVector3d lo = s.points.colwise().minCoeff(), hi = s.points.colwise().maxCoeff();
  const double l0 = lo[length_axis], len = std::max(hi[length_axis] - lo[length_axis], 1e-300);
  UpDetection d;
  int c = 0;
  for (int axis = 0; axis < 3; ++axis) {
    if (axis == length_axis) continue;
    for (int sign : {1, -1}) {
      const double extent = hi[axis] - lo[axis];
      const double far = sign > 0 ? hi[axis] : lo[axis];
      constexpr int kBins = 32;
      std::vector<int> bins(kBins, 0);
      const int across = 3 - axis - length_axis;
      const double mid_across = 0.5 * (lo[across] + hi[across]);
      // A slab of 5 % of the extent, deepened where needed to hold 2 % of the surface: the tip of a mirror
      // alone is too little area to tell a pattern from noise.
      std::vector<double> depth(static_cast<size_t>(s.points.rows()));
      for (Eigen::Index i = 0; i < s.points.rows(); ++i) depth[i] = std::abs(far - s.points(i, axis));
      const size_t q = depth.size() / 50;
      std::nth_element(depth.begin(), depth.begin() + q, depth.end());
      const double thickness = std::max(0.05 * extent, depth[q]);
      long total = 0, front = 0, middle = 0, left = 0;
      for (Eigen::Index i = 0; i < s.points.rows(); ++i) {
        if (std::abs(far - s.points(i, axis)) > thickness) continue;
        const double u = (s.points(i, length_axis) - l0) / len;
        ++total;
        front += u >= 0.5;
        left += s.points(i, across) < mid_across;
        middle += u >= 0.4 && u <= 0.6;
        ++bins[std::clamp(static_cast<int>(u * kBins), 0, kBins - 1)];
      }
      double score = 0;
      if (total > 0) {
        const double covered =
            static_cast<double>(std::count_if(bins.begin(), bins.end(), [](int b) { return b > 0; })) / kBins;
        const double balance = 2.0 * static_cast<double>(std::min(front, total - front)) / total;
        const double symmetry = 2.0 * static_cast<double>(std::min(left, total - left)) / total;
        score = balance * symmetry * (1.0 - static_cast<double>(middle) / total) * (1.0 - covered);
      }
      d.candidates[c] = AxisDirection{axis, sign};
      d.scores[c++] = score;
    }
  }
  std::array<int, 4> order = {0, 1, 2, 3};
  std::sort(order.begin(), order.end(), [&](int a, int b) { return d.scores[a] > d.scores[b]; });
  d.up = AxisDirection{d.candidates[order[0]].axis, -d.candidates[order[0]].sign};
  d.margin = d.scores[order[0]] - d.scores[order[1]];
  return d;
}

void to_json(nlohmann::json& j, const CanonicalFrame& f) {
  nlohmann::json rot = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) rot.push_back({f.rotation(r, 0), f.rotation(r, 1), f.rotation(r, 2)});
  j = {{"rotation", rot},
       {"scale", f.scale},
       {"translation", {f.translation.x(), f.translation.y(), f.translation.z()}},
       {"up", f.up},
       {"front", f.front},
       {"up_source", f.up_source},
       {"front_source", f.front_source},
       {"length_source", f.length_source},
       {"unit", f.unit},
       {"scale_source", f.scale_source},
       {"up_scores", f.up_scores},
       {"up_margin", f.up_margin},
       {"mirror_asymmetry", f.mirror_asymmetry},
       {"mirror_far_share", f.mirror_far_share},
       {"convention",
        "canonical = scale * rotation * cad + translation; canonical frame: x width, y height (ground at +y, "
        "roof at -y), z length (front at +z), metres, bounding box centred"}};
}

void from_json(const nlohmann::json& j, CanonicalFrame& f) {
  f = CanonicalFrame();
  try {
    const auto& rot = j.at("rotation");
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) f.rotation(r, c) = rot.at(r).at(c).get<double>();
    f.scale = j.at("scale").get<double>();
    for (int k = 0; k < 3; ++k) f.translation[k] = j.at("translation").at(k).get<double>();
    f.up = j.at("up").get<std::string>();
    f.front = j.at("front").get<std::string>();
    f.up_source = j.at("up_source").get<std::string>();
    f.front_source = j.at("front_source").get<std::string>();
    f.length_source = j.at("length_source").get<std::string>();
    f.unit = j.at("unit").get<std::string>();
    f.scale_source = j.at("scale_source").get<std::string>();
    f.up_scores = j.at("up_scores").get<std::array<double, 4>>();
    f.up_margin = j.at("up_margin").get<double>();
    if (j.contains("mirror_asymmetry"))
      f.mirror_asymmetry = j.at("mirror_asymmetry").get<std::array<double, 3>>();
    if (j.contains("mirror_far_share"))
      f.mirror_far_share = j.at("mirror_far_share").get<std::array<double, 3>>();
  } catch (const nlohmann::json::exception& e) {
    throw Error(std::string("bad canonical frame record: ") + e.what());
  }
  if (!f.rotation.allFinite() || !((f.rotation * f.rotation.transpose()).isIdentity(1e-9)) ||
      std::abs(f.rotation.determinant() - 1) > 1e-9 || !(f.scale > 0 && std::isfinite(f.scale)) ||
      !f.translation.allFinite())
    throw Error(
        "bad canonical frame record: the rotation is not a rotation or the scale or translation is not "
        "finite");
}

CanonicalFrame canonical_frame_from_json(const nlohmann::json& j, const std::string& what) {
  try {
    return j.get<CanonicalFrame>();
  } catch (const Error& e) {
    throw Error("'" + what + "': " + e.what());
  }
}

CanonicalFrame canonical_frame(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const FrameOptions& o,
                               const std::string& what) {
  check_frame_options(o, "'" + what + "'");
  Eigen::Vector3d lo, hi;
  referenced_bounds(V, F, lo, hi, what);
  const Eigen::Vector3d extent = hi - lo;
  CanonicalFrame f;

  std::optional<AxisDirection> up, front;
  if (!o.up.empty()) up = parse_axis(o.up, what);
  if (!o.front.empty()) front = parse_axis(o.front, what);
  int length_axis = -1;
  if (front) {
    length_axis = front->axis;
    f.length_source = "stated";
  } else {
    for (int k = 0; k < 3; ++k)
      if ((!up || k != up->axis) && (length_axis < 0 || extent[k] > extent[length_axis])) length_axis = k;
    f.length_source = "detected";
    front = AxisDirection{length_axis, 1};
    f.front_source = "assumed";
  }
  if (!(extent[length_axis] > 0))
    throw Error("'" + what + "': the model has no extent along its length axis " +
                std::string(1, kAxisNames[length_axis]));
  // Rows of the rotation: the CAD directions that become canonical x, y (down), z (front).
  auto rotation = [&](const AxisDirection& u) {
    const Eigen::Vector3d z = front->vector(), y = -u.vector(), x = y.cross(z);
    Eigen::Matrix3d R;
    R.row(0) = x.transpose();
    R.row(1) = y.transpose();
    R.row(2) = z.transpose();
    return R;
  };
  const bool up_stated = up.has_value();
  auto find_up = [&] {
    const UpDetection d = detect_up(V, F, length_axis, what);
    AxisDirection u = d.up;
    f.up_source = "detected";
    f.up_scores = d.scores;
    f.up_margin = d.margin;
    if (d.margin < kAmbiguousMargin) {
      // No ground contact stands out (no wheels, or a shape the criterion does not fit): keep the CAD's
      // own axes as far as the length axis allows, the rotation nearest the identity.
      f.up_source = "ambiguous";
      double best = -INFINITY;
      for (const AxisDirection& c : d.candidates)
        if (rotation(c).trace() > best) best = rotation(c).trace(), u = c;
    }
    return u;
  };
  if (!up) up = find_up();
  if (f.length_source == "detected") {
    // Of the two horizontal axes the width is the one the CAD is mirror-symmetric across (an aircraft's
    // wingspan can be its longest extent, its symmetry is still across the span); where both or neither
    // are, the longest extent stays the length.
    const int a = up->axis == 0 ? 1 : 0, b = 3 - up->axis - a;
    std::array<bool, 3> horizontal{};
    horizontal[a] = horizontal[b] = true;
    // Fewer samples and a coarser scan than the sagittal plane's search: the rule only has to tell a
    // mirror image (millimetres) from none (centimetres), and it runs on every model whose front is not
    // stated.
    SagittalPlaneOptions so;
    so.samples = kSymmetrySamples;
    so.scan_samples = kSymmetrySamples / 5;
    so.scan_steps = 21;
    const std::array<SagittalPlane, 3> planes = mirror_planes_across(V, F, horizontal, so, what);
    bool symmetric[3] = {false, false, false};
    for (int k : {a, b}) {
      f.mirror_asymmetry[k] = planes[k].asymmetry;
      f.mirror_far_share[k] = planes[k].far_share;
      symmetric[k] = planes[k].asymmetry <= kSymmetricAsymmetry && planes[k].far_share <= kSymmetricFarShare;
    }
    if (symmetric[a] != symmetric[b]) {
      const int by_symmetry = symmetric[a] ? b : a;
      if (by_symmetry != length_axis && extent[by_symmetry] > 0) {
        length_axis = by_symmetry;
        front = AxisDirection{length_axis, 1};
        f.length_source = "symmetry";
        // The up detection looks for the wheels along the length axis: asked again with the new one, its
        // answer is taken where it is on the same axis; otherwise the up found first stays (its axis is the
        // only one left that is neither the width nor the length; a shape without wheels, such as an
        // aircraft, gives the detection little to go on either way).
        if (!up_stated) {
          const CanonicalFrame first = f;
          const AxisDirection first_up = *up;
          up = find_up();
          if (up->axis != first_up.axis) {
            f.up_source = first.up_source, f.up_scores = first.up_scores, f.up_margin = first.up_margin;
            up = first_up;
          }
        }
      }
    }
  }
  f.up = up->str();
  f.front = front->str();
  f.rotation = rotation(*up);

  if (o.length > 0) {
    f.scale = o.length / extent[length_axis];
    f.unit = "length";
    f.scale_source = "stated";
  } else if (!o.unit.empty()) {
    f.scale = unit_to_metres(o.unit, what);
    f.unit = o.unit;
    f.scale_source = "stated";
  }
  if (o.center) {
    // Height and length on the box's centre, the width on the sagittal plane (the mirror plane of a
    // symmetric conversion), which a one-sided part does not move.
    f.translation = -f.scale * (f.rotation * (0.5 * (lo + hi)));
    Eigen::MatrixXd C;
    apply_frame(f, V, C);
    f.translation.x() -= sagittal_plane(C, F, SagittalPlaneOptions(), what).offset;
  }
  return f;
}

void apply_frame(const CanonicalFrame& f, const Eigen::MatrixXd& V, Eigen::MatrixXd& out) {
  const Eigen::Matrix3d A = f.scale * f.rotation;
  out = (V * A.transpose()).rowwise() + f.translation.transpose();
}

std::string describe(const CanonicalFrame& f) {
  Eigen::Index width_axis = 0;
  f.rotation.row(0).cwiseAbs().maxCoeff(&width_axis);
  std::string s = "up " + f.up + " (" + f.up_source;
  if (f.up_source == "detected") s += ", margin " + format_double(f.up_margin);
  if (f.up_source == "ambiguous")
    s += ": no ground contact stands out (margin " + format_double(f.up_margin) +
         "), the CAD's own axes kept; state --up";
  s += "), front " + f.front + " (" +
       (f.front_source == "assumed" ? std::string("assumed: front/back is ambiguous, the CAD's + length "
                                                  "direction kept")
                                    : f.front_source) +
       "), length axis " + f.front.substr(1) + " (" +
       (f.length_source == "symmetry"
            ? std::string("detected: the CAD is mirror-symmetric across ") + kAxisNames[width_axis] +
                  ", which the longest-extent rule took for the length"
            : f.length_source) +
       "), scale " + format_double(f.scale) + " (" +
       (f.scale_source == "assumed" ? std::string("assumed metres")
        : f.unit == "length"        ? std::string("--length")
                                    : "--unit " + f.unit) +
       ")";
  return s;
}

}  // namespace shape
