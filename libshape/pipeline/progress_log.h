#pragma once
// Progress of a long run on a stream (stderr): human-readable lines with per-item ETA, JSON lines for
// machines (`--log-json`: one object per line, always with "event"), or nothing (`--quiet`). Items may be
// reported from several threads at once (each call writes whole lines).
#include <mutex>
#include <ostream>
#include <string>

#include <nlohmann/json.hpp>

namespace shape {

enum class LogMode { Text, Json, Quiet };

class ProgressLog {
 public:
  ProgressLog(std::ostream& out, LogMode mode) : out_(out), mode_(mode) {}

  // A step with `items` items begins (items = 0 for a step without items), `workers` items at a time.
  void begin_step(const std::string& step, int items, int workers = 1);
  // Item `index` (0-based) of the current step is finished: `cached` when its stamp was current, else it
  // took `seconds`. The ETA extrapolates the mean time of the items actually computed in this step, shared
  // among the workers.
  void item(const std::string& name, int index, bool cached, double seconds,
            const nlohmann::json& figures = {});
  void end_step(double seconds);
  // A free-form note (skipped inputs, what was gathered from shards).
  void note(const std::string& text);

 private:
  void emit(const nlohmann::json& event, const std::string& text);

  std::ostream& out_;
  LogMode mode_;
  std::string step_;
  std::mutex mutex_;
  int items_ = 0, workers_ = 1, computed_ = 0, finished_ = 0;
  double computed_seconds_ = 0;
};

// "1h02m", "3m05s", "12.3s".
std::string format_duration(double seconds);

}  // namespace shape
