#pragma once
// Resumable pipeline steps. A step (or one car of a step) is identified by a name such as "convert/aodi-a6"
// and keyed by the SHA-256 of the canonical JSON of everything it depends on: input content hashes,
// parameters, tool version (step_key). When all of its outputs have been written (atomically, see
// io/atomic_write.h) the step writes its stamp, ROOT/steps/<name>.json = {"step", "key", "outputs":
// {relative path: sha256}, "record": {...}}, atomically and last. A step is done when its stamp holds the
// current key and every output still has the recorded hash; a run killed at any moment therefore leaves each
// step either complete and stamped or unstamped (or stamped under an older key), and the next run redoes
// exactly those. The record carries the step's figures, so a skipped step still reports them.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace shape {

// SHA-256 of `description.dump()` (nlohmann's objects are key-sorted, so equal content gives equal keys).
std::string step_key(const nlohmann::json& description);

class StepCache {
 public:
  explicit StepCache(std::filesystem::path root) : root_(std::move(root)) {}

  const std::filesystem::path& root() const { return root_; }
  std::filesystem::path stamp_path(const std::string& step) const;

  // The record of `step` when it is done under `key`; empty otherwise (no stamp, another key, an unreadable
  // stamp, an output missing or changed). Never throws for a bad stamp: a bad stamp means "not done".
  std::optional<nlohmann::json> done(const std::string& step, const std::string& key) const;

  // Hashes `outputs` (paths relative to root, already written) and writes the stamp. Throws shape::Error
  // when an output is missing or the stamp cannot be written.
  void mark_done(const std::string& step, const std::string& key, const std::vector<std::string>& outputs,
                 const nlohmann::json& record = nlohmann::json::object()) const;

  // Copies `step` from another cache (a shard's bundle) when it is done there under `key`: the outputs
  // first, then the stamp, each atomically. Returns whether it was copied. Throws shape::Error when a copy
  // fails.
  bool import_from(const StepCache& other, const std::string& step, const std::string& key) const;

 private:
  std::filesystem::path root_;
};

// Removes the temporaries an interrupted atomic write leaves behind (".NAME.tmp.PID.N") in `dir` and its
// sub-folders. Returns how many were removed. Never throws.
int remove_stale_temporaries(const std::filesystem::path& dir);

// Holds an exclusive advisory lock (flock) on `path` (created if needed) for the object's lifetime, so two
// builds never write one bundle at once; the kernel drops it when the process dies, even by kill -9.
// Throws shape::Error naming the file when it cannot be created or another process holds the lock.
class ExclusiveLock {
 public:
  explicit ExclusiveLock(const std::filesystem::path& path);
  ~ExclusiveLock();
  ExclusiveLock(const ExclusiveLock&) = delete;
  ExclusiveLock& operator=(const ExclusiveLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace shape
