#pragma once
// SHA-256 (OpenSSL) of bytes and files: the content hashes the build manifest records and the step cache
// keys its outputs by.
#include <filesystem>
#include <string>

namespace shape {

// Lower-case hex digest of `bytes`. Throws shape::Error only if OpenSSL itself fails.
std::string sha256_hex(const std::string& bytes);

// Lower-case hex digest of a file's content, read in blocks. Throws shape::Error naming the file when it
// cannot be opened or read.
std::string sha256_file(const std::filesystem::path& path);

}  // namespace shape
