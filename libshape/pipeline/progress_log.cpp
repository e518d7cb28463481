#include "libshape/pipeline/progress_log.h"

#include <cmath>
#include <cstdio>

namespace shape {

std::string format_duration(double seconds) {
  char buf[32];
  if (!std::isfinite(seconds) || seconds < 0) return "?";
  const long s = std::lround(seconds);
  if (seconds < 60)
    std::snprintf(buf, sizeof buf, "%.1fs", seconds);
  else if (s < 3600)
    std::snprintf(buf, sizeof buf, "%ldm%02lds", s / 60, s % 60);
  else
    std::snprintf(buf, sizeof buf, "%ldh%02ldm", s / 3600, (s % 3600) / 60);
  return buf;
}

void ProgressLog::emit(const nlohmann::json& event, const std::string& text) {
  if (mode_ == LogMode::Quiet) return;
  if (mode_ == LogMode::Json)
    out_ << event.dump() << "\n";
  else
    out_ << text << "\n";
  out_.flush();
}

void ProgressLog::begin_step(const std::string& step, int items, int workers) {
  const std::lock_guard<std::mutex> lock(mutex_);
  step_ = step;
  workers_ = workers < 1 ? 1 : workers;
  items_ = items;
  computed_ = finished_ = 0;
  computed_seconds_ = 0;
  emit({{"event", "begin"}, {"step", step}, {"items", items}},
       "[" + step + "] " + (items > 0 ? std::to_string(items) + " items" : std::string("start")));
}

void ProgressLog::item(const std::string& name, int index, bool cached, double seconds,
                       const nlohmann::json& figures) {
  const std::lock_guard<std::mutex> lock(mutex_);
  ++finished_;
  if (!cached) {
    ++computed_;
    computed_seconds_ += seconds;
  }
  const int left = items_ - finished_;
  const double eta = computed_ > 0 ? computed_seconds_ / computed_ * left / workers_ : 0;
  nlohmann::json e = {{"event", "item"}, {"step", step_},    {"name", name},       {"index", index},
                      {"items", items_}, {"cached", cached}, {"seconds", seconds}, {"eta_seconds", eta}};
  std::string text = "[" + step_ + " " + std::to_string(index + 1) + "/" + std::to_string(items_) + "] " +
                     name + (cached ? "  (done before, skipped)" : "  " + format_duration(seconds));
  if (!figures.is_null()) {
    e["figures"] = figures;
    for (const auto& [k, v] : figures.items())
      if (v.is_number()) {
        char buf[64];
        std::snprintf(buf, sizeof buf, "  %s %.4g", k.c_str(), v.get<double>());
        text += buf;
      }
  }
  if (left > 0 && computed_ > 0) text += "  ETA " + format_duration(eta);
  emit(e, text);
}

void ProgressLog::end_step(double seconds) {
  const std::lock_guard<std::mutex> lock(mutex_);
  emit({{"event", "end"}, {"step", step_}, {"seconds", seconds}},
       "[" + step_ + "] done in " + format_duration(seconds));
}

void ProgressLog::note(const std::string& text) {
  const std::lock_guard<std::mutex> lock(mutex_);
  emit({{"event", "note"}, {"text", text}}, "  " + text);
}

}  // namespace shape
