#include "libshape/report/write_report.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <map>
#include <optional>
#include <sstream>

#include "libshape/core/error.h"
#include "libshape/io/atomic_write.h"
#include "libshape/io/read_mesh.h"
#include "libshape/pipeline/records.h"
#include "libshape/report/bundle_problems.h"
#include "libshape/report/render_mesh.h"
#include "libshape/report/write_viewer.h"
#include "libshape/runtime/shape_basis.h"

namespace shape {

namespace fs = std::filesystem;

namespace {

const Rgb kBody{170, 185, 210}, kMean{200, 180, 150}, kCad{225, 190, 170};

std::string esc(const std::string& s) {
  std::string o;
  for (char c : s) {
    if (c == '<')
      o += "&lt;";
    else if (c == '>')
      o += "&gt;";
    else if (c == '&')
      o += "&amp;";
    else if (c == '"')
      o += "&quot;";
    else
      o += c;
  }
  return o;
}

// A figure, or a dash where it was not measured (NaN).
std::string fmt(double v, const char* f = "%.3f", double mul = 1) {
  if (!std::isfinite(v)) return "&ndash;";
  char buf[64];
  std::snprintf(buf, sizeof buf, f, v * mul);
  return buf;
}

constexpr double kNone = std::numeric_limits<double>::quiet_NaN();

template <typename T, typename F>
double field_or_none(const std::optional<T>& record, F field) {
  return record ? static_cast<double>(field(*record)) : kNone;
}

std::string img_tag(const std::string& file, const std::string& alt, int w, int h) {
  return "<img src=\"img/" + esc(file) + "\" alt=\"" + esc(alt) + "\" width=\"" + std::to_string(w) +
         "\" height=\"" + std::to_string(h) + "\">";
}

std::string figure(const std::string& img, const std::string& caption) {
  return "<figure>" + img + "<figcaption>" + caption + "</figcaption></figure>";
}

// The landmarks of one view on a shaded render: visible ones (depth test against the render) as discs
// coloured by vote margin, numbered.
Image landmark_picture(const Eigen::MatrixXd& V, const Eigen::MatrixXi& F, const std::vector<int>& ids,
                       const std::vector<double>& margin01, double azimuth, int w, int h) {
  const ReportView view = report_view(V, 15, azimuth, w, h);
  FaceBuffer fb;
  Image img = render_shaded(V, F, view, w, h, kMean, &fb);
  const Eigen::MatrixXd P = project_to_pixels(view.to_world(V), view.camera, w, h);
  const double tol = 0.02 * view.box_radius;
  for (size_t k = 0; k < ids.size(); ++k) {
    const int v = ids[k];
    if (v < 0 || v >= P.rows()) continue;
    const int x = static_cast<int>(P(v, 0)), y = static_cast<int>(P(v, 1));
    if (x < 0 || y < 0 || x >= w || y >= h) continue;
    bool seen = false;
    for (int dy = -1; dy <= 1 && !seen; ++dy)
      for (int dx = -1; dx <= 1 && !seen; ++dx) {
        const int xx = std::clamp(x + dx, 0, w - 1), yy = std::clamp(y + dy, 0, h - 1);
        seen = !fb.covered(xx, yy) || P(v, 2) <= fb.depth[static_cast<size_t>(yy) * w + xx] + tol;
      }
    if (!seen) continue;
    draw_disc(img, P(v, 0), P(v, 1), 4.5, ramp_color(margin01[k]), {0, 0, 0});
    draw_text(img, static_cast<int>(P(v, 0)) + 5, static_cast<int>(P(v, 1)) - 9, std::to_string(k),
              {0, 0, 0});
  }
  return img;
}

// A cluster's mean shape and its PCA modes as V×3 displacements per unit coefficient, from the bundle as the
// runtime loaded it (runtime/shape_basis.h: GSNet's layout, checked); a cluster of one car has no mode.
struct ClusterShapes {
  Eigen::MatrixXd mean;
  Eigen::MatrixXi F;
  std::vector<Eigen::MatrixXd> modes;
};

ClusterShapes cluster_shapes(const ShapeBasis& basis, int k) {
  using Rows3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
  const RowMatrixXd& S = basis.stacked();  // mean_k in row k, component c in row K + c, vertex-major
  const auto mesh = [&](Eigen::Index row) {
    return Eigen::MatrixXd(Eigen::Map<const Rows3>(S.row(row).data(), basis.num_vertices(), 3));
  };
  ClusterShapes s;
  s.mean = mesh(k);
  s.F = basis.faces();
  for (int m = 0; m < basis.components(k); ++m)
    s.modes.push_back(mesh(basis.num_clusters() + basis.component_offset(k) + m));
  return s;
}

// The bundle's manifest, which must be complete (a whole build, not a shard).
Manifest read_complete_manifest(const fs::path& bundle) {
  Manifest m = read_manifest(bundle);
  const std::string path = (bundle / "manifest.json").string();
  if (!m.complete || !m.landmarks)
    throw Error("'" + path + "': the bundle is incomplete (a shard, or a build that has not finished)");
  return m;
}

std::string error_row(const std::string& what, const std::optional<LandmarkError>& e) {
  if (!e) return "";
  return "<tr><td>" + what + "</td><td>" + std::to_string(e->cars) + "</td><td>" + std::to_string(e->count) +
         "</td><td>" + fmt(e->median_px, "%.1f") + "</td><td>" + fmt(e->mean_px, "%.1f") + "</td><td>" +
         fmt(e->within_5pct, "%.1f%%", 100) + "</td></tr>\n";
}

}  // namespace

ReportSummary write_report(const fs::path& bundle, const fs::path& out, const ReportOptions& opt) {
  const Manifest m = read_complete_manifest(bundle);
  const ShapeBasis basis = ShapeBasis::load(bundle);
  const fs::path img_dir = out / "img";
  ReportSummary summary;
  summary.problems = bundle_problems(bundle, m, basis);
  if (opt.viewer) find_three_js(opt.viewer_options.three_dir);  // before any file is written
  const int tw = opt.thumb_width, th = opt.thumb_width * 5 / 8;
  std::vector<CarRecord> cars;  // the cars in the bundle (a failed one, left out, has no mesh)
  for (const auto& c : m.cars)
    if (c.status == CarStatus::Converted) cars.push_back(c);
  const std::vector<ClusterSummary>& clusters = m.clusters;
  const LandmarksRecord& lm = *m.landmarks;
  const bool gsnet = m.inputs.gsnet.has_value();
  std::map<std::string, const CarRecord*> car_by_name;
  for (const auto& c : cars) car_by_name[c.name] = &c;

  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>shapekit report</title>\n"
          "<style>body{font-family:sans-serif;margin:1.5em;color:#222}table{border-collapse:collapse;margin:."
          "5em 0}"
          "td,th{border:1px solid #bbb;padding:2px "
          "6px;text-align:right}th{background:#eee}td:first-child{text-align:left}"
          "figure{display:inline-block;margin:4px;text-align:center}figcaption{font-size:12px}"
          ".warn{background:#fdd;padding:.5em;font-weight:bold}.key span{padding:0 .5em}</style>\n"
          "<script>window.addEventListener('load',function(){var "
          "im=Array.prototype.slice.call(document.images);"
          "var bad=im.filter(function(i){return !(i.complete&&i.naturalWidth>0);});"
          "document.body.setAttribute('data-images-total',im.length);document.body.setAttribute('data-images-"
          "broken',bad.length);"
          "if(bad.length){var p=document.createElement('p');p.className='warn';p.textContent=bad.length+' "
          "picture(s) failed to load';"
          "document.body.insertBefore(p,document.body.firstChild);}});</script>\n</head><body>\n";
  html << "<h1>shapekit report</h1>\n<p>Bundle <code>"
       << esc(fs::absolute(bundle).lexically_normal().string()) << "</code>, shapekit " << esc(m.version)
       << ", built " << esc(m.created) << ": " << cars.size() << " cars, " << clusters.size()
       << " clusters, template of " << m.templ.vertices << " vertices.</p>\n";
  if (opt.viewer) html << "<p><a href=\"viewer.html\">Interactive 3D viewer</a> (WebGL; docs/inspect.md)</p>\n";
  for (const std::string& p : summary.problems) html << "<p class=\"warn problem\">" << esc(p) << "</p>\n";

  // Cluster table.
  html << "<h2>Clusters</h2>\n<table><tr><th>cluster</th><th>size</th><th>components</th><th>explained "
          "variance "
          "(first modes)</th><th>cumulative</th><th>LOO error (mm)</th></tr>\n";
  for (const auto& c : clusters) {
    std::string ratios;
    double cum = 0;
    int shown = 0;
    for (double r : c.variance_ratio) {
      cum += r;
      if (shown++ < 4) ratios += fmt(r, "%.1f%%", 100) + " ";
    }
    html << "<tr><td>" << c.index << "</td><td>" << c.size << "</td><td>" << c.components << "</td><td>"
         << ratios << "</td><td>" << fmt(cum, "%.1f%%", 100) << "</td><td>" << fmt(c.loo_mm, "%.1f")
         << "</td></tr>\n";
  }
  html << "</table>\n";

  // Landmark vote margins, normalised for colouring.
  std::vector<int> landmark_ids;
  std::vector<double> margin01;
  double max_margin = 1;
  for (const auto& k : lm.keypoints) max_margin = std::max(max_margin, static_cast<double>(k.margin));
  for (const auto& k : lm.keypoints) {
    landmark_ids.push_back(k.vertex);
    margin01.push_back(static_cast<double>(k.margin) / max_margin);
  }

  // Per cluster: mean, sweeps, landmarks, gallery.
  std::vector<std::pair<std::string, Image>> pictures;
  for (int k = 0; k < static_cast<int>(clusters.size()); ++k) {
    const ClusterSummary& c = clusters.at(k);
    const ClusterShapes shapes = cluster_shapes(basis, k);
    const Eigen::MatrixXd& mean = shapes.mean;
    const std::string ks = std::to_string(k);
    html << "<h2>Cluster " << k << " (" << c.size << " cars)</h2>\n";
    pictures.emplace_back(
        "cluster" + ks + "_mean.png",
        render_shaded(mean, shapes.F, report_view(mean, 20, 140, 2 * tw, 2 * th), 2 * tw, 2 * th, kMean));
    html << figure(img_tag("cluster" + ks + "_mean.png", "mean shape of cluster " + ks, 2 * tw, 2 * th),
                   "mean shape")
         << "\n";

    const int modes = std::min<int>(opt.modes, static_cast<int>(shapes.modes.size()));
    if (modes > 0) html << "<h3>Modes: mean &minus;2&sigma;, mean, +2&sigma;</h3>\n";
    for (int mode = 0; mode < modes; ++mode) {
      const double sigma = std::sqrt(std::max(0.0, c.variance.at(mode)));
      html << "<div>";
      // One framing per mode, around all three shapes of the sweep, so that the change in size shows and
      // no shape is cut off at the border.
      Eigen::MatrixXd sweep(3 * mean.rows(), 3);
      sweep << mean - 2 * sigma * shapes.modes[mode], mean, mean + 2 * sigma * shapes.modes[mode];
      const ReportView view = report_view(sweep, 5, 90, tw, th);
      for (int sgn : {-2, 0, 2}) {
        const Eigen::MatrixXd Vm = mean + sgn * sigma * shapes.modes[mode];
        const std::string file =
            "cluster" + ks + "_mode" + std::to_string(mode) + "_" + std::to_string(sgn + 2) + ".png";
        pictures.emplace_back(file, render_shaded(Vm, shapes.F, view, tw, th, kMean));
        const std::string label = sgn == 0 ? "mean" : (sgn < 0 ? "&minus;2&sigma;" : "+2&sigma;");
        html << figure(img_tag(file, "cluster " + ks + " mode " + std::to_string(mode), tw, th),
                       "mode " + std::to_string(mode + 1) + ": " + label);
      }
      html << "</div>\n";
    }

    html << "<h3>Landmarks on the mean shape (number = keypoint; colour = vote margin, red 0 to green "
         << static_cast<long long>(max_margin) << " votes)</h3>\n";
    for (int side = 0; side < 2; ++side) {
      const std::string file = "cluster" + ks + "_landmarks_" + (side ? "left" : "right") + ".png";
      pictures.emplace_back(
          file, landmark_picture(mean, shapes.F, landmark_ids, margin01, side ? 135 : -135, 2 * tw, 2 * th));
      html << figure(img_tag(file, "landmarks of cluster " + ks, 2 * tw, 2 * th),
                     side ? "seen from the left" : "seen from the right");
    }
    html << "\n<h3>Members</h3>\n<div>";
    for (const std::string& name : c.members) {
      const auto it = car_by_name.find(name);
      if (it == car_by_name.end())
        throw Error("'" + (bundle / "manifest.json").string() + "': cluster " + ks + " member '" + name +
                    "' is not a converted car");
      const CarRecord& car = *it->second;
      Eigen::MatrixXd V;
      Eigen::MatrixXi F;
      if (!fs::is_regular_file(bundle / car.mesh)) {
        html << figure("", esc(name) + ": converted mesh missing");
        continue;
      }
      read_mesh(bundle / car.mesh, V, F);
      const std::string file = "car_" + name + "_shaded.png";
      pictures.emplace_back(file, render_shaded(V, F, report_view(V, 20, 140, tw, th), tw, th, kBody));
      html << figure(img_tag(file, name, tw, th),
                     esc(name) + " (IoU " +
                         fmt(field_or_none(car.evaluation, [](const ShapeEval& e) { return e.iou; })) + ")");
    }
    html << "</div>\n";
  }

  // Per-car table.
  html << "<h2>Cars</h2>\n<table><tr><th>car</th><th>id</th><th>type</th><th>cluster</th><th>IoU</"
          "th><th>worst-view IoU</th>"
          "<th>Chamfer (mm)</th><th>Hausdorff95 (mm)</th><th>LOO (mm)</th><th>convert (s)</th>";
  if (gsnet) html << "<th>GSNet IoU</th><th>GSNet Chamfer (mm)</th><th>GSNet Hausdorff95 (mm)</th>";
  html << "</tr>\n";
  const auto iou = [](const ShapeEval& e) { return e.iou; };
  const auto chamfer = [](const ShapeEval& e) { return e.chamfer; };
  const auto hausdorff95 = [](const ShapeEval& e) { return e.hausdorff95; };
  for (const auto& car : cars) {
    html << "<tr><td>" << esc(car.name) << "</td><td>" << car.id << "</td><td>" << esc(car.category)
         << "</td><td>" << (car.cluster ? std::to_string(*car.cluster) : "&ndash;") << "</td><td>"
         << fmt(field_or_none(car.evaluation, iou)) << "</td><td>"
         << fmt(field_or_none(car.evaluation, [](const ShapeEval& e) { return e.iou_min; })) << "</td><td>"
         << fmt(field_or_none(car.evaluation, chamfer), "%.1f", 1000) << "</td><td>"
         << fmt(field_or_none(car.evaluation, hausdorff95), "%.1f", 1000) << "</td><td>"
         << fmt(field_or_none(car.loo, [](const CarLoo& l) { return l.divide_conquer_mm; }), "%.1f")
         << "</td><td>"
         << fmt(field_or_none(car.conversion, [](const ConversionRecord& c) { return c.seconds; }), "%.1f")
         << "</td>";
    if (gsnet)
      html << "<td>" << fmt(field_or_none(car.gsnet_evaluation, iou)) << "</td><td>"
           << fmt(field_or_none(car.gsnet_evaluation, chamfer), "%.1f", 1000) << "</td><td>"
           << fmt(field_or_none(car.gsnet_evaluation, hausdorff95), "%.1f", 1000) << "</td>";
    html << "</tr>\n";
  }
  html << "</table>\n";

  // Landmark tables.
  html << "<h2>Landmark reprojection "
          "error</h2>\n<table><tr><th>table</th><th>cars</th><th>keypoints</th><th>median "
          "(px)</th><th>mean (px)</th><th>within 5% of box</th></tr>\n"
       << error_row("ours, in sample", lm.error.in_sample) << error_row("ours, held out", lm.error.held_out)
       << error_row("GSNet's release", lm.error.reference) << "</table>\n";
  html << "<table><tr><th>keypoint</th><th>landmark vertex</th><th>votes</th><th>margin</th><th>cars "
          "labelling</th>"
          "<th>mean error (px)</th>"
       << (lm.error.reference ? "<th>GSNet mean error (px)</th>" : "") << "</tr>\n";
  const auto per_keypoint = [](const LandmarkError& e, size_t k) {
    return k < e.keypoint_mean_px.size() ? e.keypoint_mean_px[k] : kNone;
  };
  for (size_t k = 0; k < lm.keypoints.size(); ++k) {
    const LandmarkKeypoint& kp = lm.keypoints[k];
    html << "<tr><td>" << k << "</td><td>" << kp.vertex << "</td><td>" << kp.votes << "</td><td>" << kp.margin
         << "</td><td>" << kp.cars_labelled << "</td><td>" << fmt(per_keypoint(lm.error.in_sample, k), "%.1f")
         << "</td>";
    if (lm.error.reference) html << "<td>" << fmt(per_keypoint(*lm.error.reference, k), "%.1f") << "</td>";
    html << "</tr>\n";
  }
  html << "</table>\n";

  // Silhouettes: CAD over converted mesh.
  html
      << "<h2>Silhouettes</h2>\n<p class=\"key\"><span style=\"color:rgb(230,80,60)\">&#9632; CAD only</span>"
         "<span style=\"color:rgb(60,130,230)\">&#9632; converted only</span><span "
         "style=\"color:rgb(90,90,110)\">"
         "&#9632; both</span></p>\n";
  const double views[3][2] = {{0, 90}, {20, 140}, {89, 0}};
  const char* view_names[3] = {"side", "front 3/4", "top"};
  const int S = opt.silhouette_size;
  for (const auto& car : cars) {
    const std::string& name = car.name;
    const fs::path cad = car.cad;
    if (!fs::is_regular_file(bundle / car.mesh)) {
      html << "<p>" << esc(name) << ": converted mesh missing, no silhouettes.</p>\n";
      continue;
    }
    if (!fs::is_regular_file(cad)) {
      ++summary.cars_without_cad;
      html << "<p>" << esc(name) << ": CAD file <code>" << esc(cad.string())
           << "</code> not found, no silhouettes.</p>\n";
      continue;
    }
    Eigen::MatrixXd cV, V;
    Eigen::MatrixXi cF, F;
    read_mesh(cad, cV, cF);
    read_mesh(bundle / car.mesh, V, F);
    html << "<div><b>" << esc(name) << "</b><br>";
    const std::string cad_file = "car_" + name + "_cad.png";
    pictures.emplace_back(cad_file,
                          render_shaded(cV, cF, report_view(cV, 20, 140, S * 8 / 5, S), S * 8 / 5, S, kCad));
    html << figure(img_tag(cad_file, name + " CAD", S * 8 / 5, S), "CAD model");
    Eigen::MatrixXd both(cV.rows() + V.rows(), 3);  // framed around both, so neither is cut off
    both << cV, V;
    for (int v = 0; v < 3; ++v) {
      double iou = 0;
      const std::string file = "car_" + name + "_sil" + std::to_string(v) + ".png";
      pictures.emplace_back(file, render_silhouette_overlay(
                                      cV, cF, V, F, report_view(both, views[v][0], views[v][1], S, S), S, iou));
      char cap[96];
      std::snprintf(cap, sizeof cap, "%s: IoU %.3f", view_names[v], iou);
      html << figure(img_tag(file, name + " " + view_names[v], S, S), cap);
    }
    html << "</div>\n";
  }
  html << "<p>Per-car figures, parameters and input hashes: <code>manifest.json</code> in the "
          "bundle.</p>\n</body></html>\n";

  for (const auto& [file, img] : pictures) write_png(img_dir / file, img);
  if (opt.viewer) {
    const ViewerSummary v = write_viewer(bundle, m, basis, summary.problems, out, opt.viewer_options);
    summary.car_files = v.car_files;
  }
  write_text_atomically(out / "index.html", html.str());
  summary.images = static_cast<int>(pictures.size());
  summary.cars = static_cast<int>(cars.size());
  summary.clusters = static_cast<int>(clusters.size());
  return summary;
}

}  // namespace shape
