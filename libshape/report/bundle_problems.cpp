#include "libshape/report/bundle_problems.h"

#include <algorithm>
#include <map>

#include "libshape/core/error.h"

namespace shape {

namespace fs = std::filesystem;

std::vector<std::string> bundle_problems(const fs::path& bundle, const Manifest& m, const ShapeBasis& basis) {
  const std::string where = "'" + (bundle / "manifest.json").string() + "': ";
  const auto refuse = [&](const std::string& why) { throw Error(where + why + "; the bundle is inconsistent"); };
  if (static_cast<int>(m.clusters.size()) != basis.num_clusters())
    refuse(std::to_string(m.clusters.size()) + " clusters, but the bundle's files hold " +
           std::to_string(basis.num_clusters()));
  if (m.templ.vertices != basis.num_vertices())
    refuse("a template of " + std::to_string(m.templ.vertices) + " vertices, but the mean shapes have " +
           std::to_string(basis.num_vertices()));

  std::map<std::string, int> cluster_of;  // car name → its cluster in the manifest's car list
  for (const CarRecord& car : m.cars)
    if (car.cluster) cluster_of[car.name] = *car.cluster;
  for (const auto& [name, k] : cluster_of)
    if (k < 0 || k >= basis.num_clusters())
      refuse("car '" + name + "' is in cluster " + std::to_string(k) + ", outside 0.." +
             std::to_string(basis.num_clusters() - 1));

  std::vector<std::string> cluster_problems;
  for (int k = 0; k < basis.num_clusters(); ++k) {
    const ClusterSummary& c = m.clusters[k];
    const std::string ks = "cluster " + std::to_string(k);
    if (c.components != basis.components(k))
      refuse(ks + " has " + std::to_string(c.components) + " components, but its basis file holds " +
             std::to_string(basis.components(k)));
    if (static_cast<int>(c.variance.size()) < c.components)
      refuse(ks + " lists " + std::to_string(c.variance.size()) + " variances for " +
             std::to_string(c.components) + " components");
    if (c.size != static_cast<int>(c.members.size()))
      refuse(ks + " has size " + std::to_string(c.size) + " but " + std::to_string(c.members.size()) +
             " members");
    for (const std::string& name : c.members) {
      const auto it = cluster_of.find(name);
      if (it == cluster_of.end()) refuse(ks + " lists '" + name + "', which is no clustered car of the manifest");
      if (it->second != k)
        refuse(ks + " lists '" + name + "', whose car is in cluster " + std::to_string(it->second));
    }
    if (c.members.size() == 1)
      cluster_problems.push_back(ks + " has one member (" + c.members[0] +
                                 "): it is that car's shape, with no mode and no leave-one-out error");
    else if (c.components == 0)
      cluster_problems.push_back(ks + " has no PCA component: its members do not vary");
  }
  for (const auto& [name, k] : cluster_of) {
    const std::vector<std::string>& members = m.clusters[k].members;
    if (std::find(members.begin(), members.end(), name) == members.end())
      refuse("car '" + name + "' is in cluster " + std::to_string(k) + ", which does not list it");
  }

  std::vector<std::string> problems;
  for (const CarRecord& car : m.cars) {
    if (car.status == CarStatus::Failed) {
      problems.push_back("car " + car.name + ": its conversion failed (" + car.error + "); it is not in the bundle");
      continue;
    }
    if (!fs::is_regular_file(bundle / car.mesh))
      problems.push_back("car " + car.name + ": its converted mesh '" + (bundle / car.mesh).string() +
                         "' is missing");
    if (!fs::is_regular_file(car.cad)) problems.push_back("car " + car.name + ": its CAD file '" + car.cad + "' is missing");
  }
  problems.insert(problems.end(), cluster_problems.begin(), cluster_problems.end());
  return problems;
}

}  // namespace shape
