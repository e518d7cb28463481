#pragma once
// Atomic file output: the content goes to a temporary file beside the target, is flushed, and is renamed
// over the target only when complete, so an interrupted run never leaves a half-written file under the
// final name. Missing parent folders are created.
#include <filesystem>
#include <functional>
#include <ostream>
#include <string>

namespace shape {

// Writes `path` atomically by calling `write` on a stream to the temporary file.
// Throws shape::Error naming `path` when the folder cannot be created, the file cannot be opened or
// written, or the rename fails; the temporary file is removed on failure.
void write_file_atomically(const std::filesystem::path& path, const std::function<void(std::ostream&)>& write,
                           bool binary = false);

// Convenience: writes `content` to `path` atomically (text mode).
void write_text_atomically(const std::filesystem::path& path, const std::string& content);

}  // namespace shape
