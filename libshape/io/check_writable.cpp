#include "libshape/io/check_writable.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>
#include <system_error>

#include "libshape/core/error.h"

namespace shape {

namespace fs = std::filesystem;

namespace {

void probe(const fs::path& dir, const std::string& what) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec)
    throw Error("'" + what + "': cannot create the folder '" + dir.string() + "' (" + ec.message() + ")");
  if (!fs::is_directory(dir)) throw Error("'" + what + "': '" + dir.string() + "' is not a folder");
  const fs::path p = dir / (".shapekit-probe." + std::to_string(::getpid()));
  std::FILE* f = std::fopen(p.c_str(), "wb");
  if (!f)
    throw Error("'" + what + "': cannot write in '" + dir.string() + "' (" + std::strerror(errno) + ")");
  std::fclose(f);
  fs::remove(p, ec);
}

}  // namespace

void check_writable_folder(const fs::path& dir) { probe(dir, dir.string()); }

void check_writable_file(const fs::path& file) {
  if (fs::is_directory(file)) throw Error("'" + file.string() + "': is a folder, not a file");
  const fs::path dir = file.parent_path().empty() ? fs::path(".") : file.parent_path();
  probe(dir, file.string());
}

}  // namespace shape
