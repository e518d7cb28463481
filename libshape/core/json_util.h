#pragma once
// The conventions every record's JSON form shares (the records themselves: docs/pipeline.md, "Records"):
//  - an absent optional value is JSON null, and null reads back as an absent value (std::optional below);
//  - a real number that is not finite (NaN: "not measured") is JSON null, and null reads back as NaN
//    (number_or_null, number_or_nan and their vector forms);
//  - an enum is written as one lower_snake_case name and a name it does not know is an error, never a
//    silent default (SHAPE_JSON_ENUM; nlohmann's NLOHMANN_JSON_SERIALIZE_ENUM falls back to the first value).
// Readers throw nlohmann's exceptions (a missing key, a wrong type) or shape::Error; read_json_record turns
// either into one shape::Error naming the file.
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "libshape/core/error.h"

namespace nlohmann {
// A fixed-size Eigen vector is a JSON array of its N numbers.
template <int N>
struct adl_serializer<Eigen::Matrix<double, N, 1>> {
  static void to_json(json& j, const Eigen::Matrix<double, N, 1>& v) {
    j = json::array();
    for (int i = 0; i < N; ++i) j.push_back(v[i]);
  }
  static void from_json(const json& j, Eigen::Matrix<double, N, 1>& v) {
    if (!j.is_array() || j.size() != static_cast<std::size_t>(N))
      throw json::type_error::create(302, "expected an array of " + std::to_string(N) + " numbers", &j);
    for (int i = 0; i < N; ++i) v[i] = j[static_cast<std::size_t>(i)].get<double>();
  }
};

template <typename T>
struct adl_serializer<std::optional<T>> {
  static void to_json(json& j, const std::optional<T>& v) {
    if (v)
      j = *v;
    else
      j = nullptr;
  }
  static void from_json(const json& j, std::optional<T>& v) {
    if (j.is_null())
      v.reset();
    else
      v = j.get<T>();
  }
};
}  // namespace nlohmann

namespace shape {

inline nlohmann::json number_or_null(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

inline double number_or_nan(const nlohmann::json& j) {
  return j.is_null() ? std::numeric_limits<double>::quiet_NaN() : j.get<double>();
}

inline nlohmann::json numbers_or_null(const std::vector<double>& v) {
  nlohmann::json a = nlohmann::json::array();
  for (double x : v) a.push_back(number_or_null(x));
  return a;
}

inline std::vector<double> numbers_or_nan(const nlohmann::json& j) {
  if (!j.is_array()) throw nlohmann::json::type_error::create(302, "expected an array of numbers", &j);
  std::vector<double> v;
  for (const auto& x : j) v.push_back(number_or_nan(x));
  return v;
}

// Parses `text` (the content of `file`) and converts it to T with T's from_json. Throws shape::Error
// "'FILE': not JSON (...)" or "'FILE': not a valid WHAT (...)" naming nlohmann's reason (the missing key or
// wrong type, with its JSON pointer where nlohmann gives one).
template <typename T>
T parse_json_record(const std::string& text, const std::filesystem::path& file, const std::string& what) {
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw Error("'" + file.string() + "': not JSON (" + e.what() + ")");
  }
  try {
    return j.get<T>();
  } catch (const std::exception& e) {
    throw Error("'" + file.string() + "': not a valid " + what + " (" + e.what() + ")");
  }
}

}  // namespace shape

// Strict enum <-> string: SHAPE_JSON_ENUM(Type, {{Type::A, "a"}, {Type::B, "b"}}) defines to_json and
// from_json in the enclosing namespace; from_json of any other string (or a non-string) throws shape::Error
// listing the names it accepts.
#define SHAPE_JSON_ENUM(Type, ...)                                                                 \
  inline const std::vector<std::pair<Type, const char*>>& shape_json_enum_names(Type) {            \
    static const std::vector<std::pair<Type, const char*>> names = __VA_ARGS__;                    \
    return names;                                                                                  \
  }                                                                                                \
  inline void to_json(nlohmann::json& j, Type v) {                                                 \
    for (const auto& [e, name] : shape_json_enum_names(v))                                         \
      if (e == v) {                                                                                \
        j = name;                                                                                  \
        return;                                                                                    \
      }                                                                                            \
    throw ::shape::Error(#Type ": value " + std::to_string(static_cast<int>(v)) + " has no name"); \
  }                                                                                                \
  inline void from_json(const nlohmann::json& j, Type& v) {                                        \
    std::string known;                                                                             \
    for (const auto& [e, name] : shape_json_enum_names(Type{})) {                                  \
      if (j.is_string() && j.get<std::string>() == name) {                                         \
        v = e;                                                                                     \
        return;                                                                                    \
      }                                                                                            \
      known += (known.empty() ? "" : ", ") + std::string(name);                                    \
    }                                                                                              \
    throw ::shape::Error(#Type " " + j.dump() + ": expected one of " + known);                     \
  }
