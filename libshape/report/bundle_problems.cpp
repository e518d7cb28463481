#include "libshape/report/bundle_problems.h"

#include <algorithm>
#include <map>

#include "libshape/core/error.h"

namespace shape {

namespace fs = std::filesystem;

std::vector<std::string> bundle_problems(const fs::path& bundle, const nlohmann::json& m,
                                         const ShapeBasis& basis) {
  const std::string where = "'" + (bundle / "manifest.json").string() + "': ";
  const auto refuse = [&](const std::string& why) { throw Error(where + why + "; the bundle is inconsistent"); };
  const nlohmann::json& clusters = m.at("clusters");
  const nlohmann::json& cars = m.at("cars");
  if (static_cast<int>(clusters.size()) != basis.num_clusters())
    refuse(std::to_string(clusters.size()) + " clusters, but the bundle's files hold " +
           std::to_string(basis.num_clusters()));
  const long vertices = m.at("template").value("vertices", -1L);
  if (vertices != basis.num_vertices())
    refuse("a template of " + std::to_string(vertices) + " vertices, but the mean shapes have " +
           std::to_string(basis.num_vertices()));

  std::map<std::string, int> cluster_of;  // car name → its cluster in the manifest's car list
  for (const auto& car : cars)
    if (car.contains("cluster") && car["cluster"].is_number_integer())
      cluster_of[car.at("name").get<std::string>()] = car["cluster"].get<int>();
  for (const auto& [name, k] : cluster_of)
    if (k < 0 || k >= basis.num_clusters())
      refuse("car '" + name + "' is in cluster " + std::to_string(k) + ", outside 0.." +
             std::to_string(basis.num_clusters() - 1));

  std::vector<std::string> problems;
  std::vector<std::string> cluster_problems;
  for (int k = 0; k < basis.num_clusters(); ++k) {
    const nlohmann::json& c = clusters.at(k);
    const std::string ks = "cluster " + std::to_string(k);
    const int components = c.at("components").get<int>();
    if (components != basis.components(k))
      refuse(ks + " has " + std::to_string(components) + " components, but its basis file holds " +
             std::to_string(basis.components(k)));
    if (static_cast<int>(c.at("variance").size()) < components)
      refuse(ks + " lists " + std::to_string(c.at("variance").size()) + " variances for " +
             std::to_string(components) + " components");
    const nlohmann::json& members = c.at("members");
    if (c.at("size").get<int>() != static_cast<int>(members.size()))
      refuse(ks + " has size " + std::to_string(c.at("size").get<int>()) + " but " +
             std::to_string(members.size()) + " members");
    for (const auto& member : members) {
      const std::string name = member.get<std::string>();
      const auto it = cluster_of.find(name);
      if (it == cluster_of.end()) refuse(ks + " lists '" + name + "', which is no clustered car of the manifest");
      if (it->second != k)
        refuse(ks + " lists '" + name + "', whose car is in cluster " + std::to_string(it->second));
    }
    if (members.size() == 1)
      cluster_problems.push_back(ks + " has one member (" + members[0].get<std::string>() +
                                 "): it is that car's shape, with no mode and no leave-one-out error");
    else if (components == 0)
      cluster_problems.push_back(ks + " has no PCA component: its members do not vary");
  }
  for (const auto& [name, k] : cluster_of) {
    const auto& members = clusters.at(k).at("members");
    if (std::find(members.begin(), members.end(), name) == members.end())
      refuse("car '" + name + "' is in cluster " + std::to_string(k) + ", which does not list it");
  }

  for (const auto& car : cars) {
    const std::string name = car.at("name").get<std::string>();
    const std::string mesh = car.value("mesh", "");
    if (!mesh.empty() && !fs::is_regular_file(bundle / mesh))
      problems.push_back("car " + name + ": its converted mesh '" + (bundle / mesh).string() + "' is missing");
    const std::string cad = car.value("cad", "");
    if (!fs::is_regular_file(cad))
      problems.push_back("car " + name + ": its CAD file '" + cad + "' is missing");
  }
  problems.insert(problems.end(), cluster_problems.begin(), cluster_problems.end());
  return problems;
}

}  // namespace shape
