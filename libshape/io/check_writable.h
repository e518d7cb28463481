#pragma once
// Output checks made before any work, so that a long run does not fail at its end on an output it could
// never have written (`eval --json /proc/x`, a read-only bundle folder).
#include <filesystem>

namespace shape {

// Creates `dir` (and its parents) when missing and checks that a file can be created in it (by creating
// and removing a hidden probe file). Throws shape::Error naming the folder and the system's reason.
void check_writable_folder(const std::filesystem::path& dir);

// Checks that `file` could be written atomically (io/atomic_write.h): its folder exists or can be
// created, a file can be created there, and `file` is not itself a folder. Leaves `file` untouched.
// Throws shape::Error naming the file and the system's reason.
void check_writable_file(const std::filesystem::path& file);

}  // namespace shape
