// assimp, isolated. assimp's importers hang, abort and segfault on malformed files (issue 18: 52 of 400
// mutated PLY/OFF/STL files), so the import runs in a forked child process under a wall-time limit and an
// address-space limit, and hands the triangles back over a pipe; the parent validates what it receives. A
// hang, crash or abort in assimp becomes a one-line shape::Error naming the file.
#include <poll.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <fcntl.h>
#include <cerrno>
#include <chrono>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <new>
#include <string>
#include <vector>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Importer.hpp>

#include "libshape/core/error.h"
#include "libshape/io/input_file.h"
#include "libshape/io/mesh_text.h"
#include "libshape/io/read_mesh.h"

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define SHAPEKIT_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer) || __has_feature(memory_sanitizer)
#define SHAPEKIT_SANITIZED 1
#endif
#endif

namespace shape {
namespace {

namespace fs = std::filesystem;

// The child's answer: one byte, 'M' then vertex count, face count (uint64 each), the coordinates (double)
// and the indices (int32); or 'E' then a message.
void write_all(int fd, const void* data, std::size_t n) {
  const char* p = static_cast<const char*>(data);
  while (n > 0) {
    const ssize_t w = ::write(fd, p, n);
    if (w < 0 && errno == EINTR) continue;
    if (w <= 0) ::_exit(3);
    p += w;
    n -= static_cast<std::size_t>(w);
  }
}

[[noreturn]] void send_error(int fd, const std::string& msg) {
  write_all(fd, "E", 1);
  write_all(fd, msg.data(), msg.size());
  ::_exit(0);
}

// Appends the scene's triangles in the scene's frame: every node's meshes under the node's accumulated
// transform (root to node), so a multi-node scene (glTF wheels as child nodes, a shared mesh instanced by
// several nodes, COLLADA's axis and unit conversion in the root node) comes back as a viewer shows it.
// Meshes no node references are not part of the scene and are left out. A transform that mirrors
// (negative determinant) reverses the triangles' winding, as glTF specifies, so outward faces stay outward.
// The walk is iterative: a deep node chain in a malformed file must not overflow the child's stack.
// Returns how many of the meshes it met hold points or lines only (left out: they have no area).
int collect_scene(const aiScene& scene, int fd, std::vector<double>& xyz, std::vector<std::int32_t>& tri) {
  int without_triangles = 0;
  std::vector<std::pair<const aiNode*, aiMatrix4x4>> stack{
      {scene.mRootNode, scene.mRootNode->mTransformation}};
  while (!stack.empty()) {
    const aiNode* node = stack.back().first;
    const aiMatrix4x4 M = stack.back().second;
    stack.pop_back();
    const bool mirrored = M.Determinant() < 0;
    for (unsigned k = 0; k < node->mNumMeshes; ++k) {
      if (node->mMeshes[k] >= scene.mNumMeshes) send_error(fd, "assimp returned a mesh index out of range");
      const aiMesh* mesh = scene.mMeshes[node->mMeshes[k]];
      if (!(mesh->mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) {
        ++without_triangles;
        continue;
      }
      const std::size_t base = xyz.size() / 3;
      for (unsigned i = 0; i < mesh->mNumVertices; ++i) {
        const aiVector3D p = M * mesh->mVertices[i];
        xyz.push_back(p.x);
        xyz.push_back(p.y);
        xyz.push_back(p.z);
      }
      for (unsigned f = 0; f < mesh->mNumFaces; ++f) {
        const aiFace& face = mesh->mFaces[f];
        if (face.mNumIndices != 3) continue;
        for (int c = 0; c < 3; ++c) {
          const unsigned corner = face.mIndices[mirrored ? 2 - c : c];
          const std::size_t idx = base + corner;
          if (corner >= mesh->mNumVertices || idx > 0x7fffffff)
            send_error(fd, "assimp returned a face index out of range");
          tri.push_back(static_cast<std::int32_t>(idx));
        }
      }
    }
    // Children in reverse, so they are visited (and their vertices written) in the file's order.
    for (unsigned c = node->mNumChildren; c-- > 0;)
      stack.emplace_back(node->mChildren[c], M * node->mChildren[c]->mTransformation);
  }
  return without_triangles;
}

[[noreturn]] void child_import(const std::string& file, int fd) {
  try {
    Assimp::Importer importer;
    // Triangulate polygons; keep vertices as the file orders them as far as the format allows.
    const aiScene* scene = importer.ReadFile(
        file, aiProcess_Triangulate | aiProcess_SortByPType | aiProcess_ValidateDataStructure);
    if (!scene || !scene->mRootNode)
      send_error(fd, std::string("cannot be read as a mesh (") + importer.GetErrorString() + ")");
    std::vector<double> xyz;
    std::vector<std::int32_t> tri;
    const int without_triangles = collect_scene(*scene, fd, xyz, tri);
    if (tri.empty() && without_triangles > 0)
      send_error(fd, "empty mesh (no faces): its " + std::to_string(without_triangles) +
                         " mesh(es) hold only points or lines");
    const std::uint64_t counts[2] = {xyz.size() / 3, tri.size() / 3};
    write_all(fd, "M", 1);
    write_all(fd, counts, sizeof counts);
    write_all(fd, xyz.data(), xyz.size() * sizeof(double));
    write_all(fd, tri.data(), tri.size() * sizeof(std::int32_t));
    ::_exit(0);
  } catch (const std::bad_alloc&) {
    send_error(fd, "assimp ran out of memory");
  } catch (const std::exception& e) {
    send_error(fd, std::string("cannot be read as a mesh (") + e.what() + ")");
  } catch (...) {
    send_error(fd, "cannot be read as a mesh (unknown exception in assimp)");
  }
}

// The child's address-space limit: what the process already maps (it inherits the parent's mappings) plus
// the allowance.
void limit_memory(std::uint64_t allowance) {
#ifndef SHAPEKIT_SANITIZED  // sanitizers reserve terabytes of shadow memory up front
  std::uint64_t pages = 0;
  std::ifstream("/proc/self/statm") >> pages;
  const rlim_t limit =
      static_cast<rlim_t>(pages * static_cast<std::uint64_t>(::sysconf(_SC_PAGESIZE)) + allowance);
  const rlimit r{limit, limit};
  ::setrlimit(RLIMIT_AS, &r);
#else
  (void)allowance;
#endif
}

}  // namespace

void read_with_assimp(const fs::path& path, Eigen::MatrixXd& V, Eigen::MatrixXi& F,
                      const AssimpLimits& limits) {
  const std::string file = path.string();
  const std::string name = "'" + file + "'";
  {
    std::error_code ec;
    if (!fs::exists(path, ec)) throw Error(name + ": no such file");
    if (fs::is_directory(path, ec)) throw Error(name + ": is a folder, not a file");
    if (!std::ifstream(path, std::ios::binary)) throw Error(name + ": cannot be opened for reading");
  }
  // Through a symbolic link, assimp would look for the files a scene refers to (a glTF's .bin) beside the
  // link; they lie beside the file it points to.
  std::error_code ec;
  const fs::path real = fs::canonical(path, ec);
  const std::string import_path = ec ? file : real.string();
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0)
    throw Error(name + ": cannot start the assimp import (pipe: " + std::strerror(errno) + ")");
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    throw Error(name + ": cannot start the assimp import (fork: " + std::strerror(errno) + ")");
  }
  if (pid == 0) {
    ::close(fds[0]);
    // The host's crash handlers (a fuzzer's, a sanitizer's, Python's) must not run for assimp's crash: the
    // default action ends the child and the parent names the signal. assimp's own messages (ai_assert) are
    // not ours to print.
    for (int sig : {SIGSEGV, SIGBUS, SIGABRT, SIGILL, SIGFPE}) ::signal(sig, SIG_DFL);
    ::signal(SIGPIPE, SIG_IGN);
    if (const int devnull = ::open("/dev/null", O_WRONLY); devnull >= 0) {
      ::dup2(devnull, STDOUT_FILENO);
      ::dup2(devnull, STDERR_FILENO);
    }
    const rlimit no_core{0, 0};
    ::setrlimit(RLIMIT_CORE, &no_core);
    limit_memory(limits.memory_bytes);
    child_import(import_path, fds[1]);
  }
  ::close(fds[1]);

  std::string reply;
  bool timed_out = false, too_big = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(limits.seconds);
  char buf[1 << 16];
  while (true) {
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now());
    if (left.count() <= 0) {
      timed_out = true;
      break;
    }
    pollfd p{fds[0], POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(std::min<long long>(left.count(), 1000)));
    if (r < 0 && errno == EINTR) continue;
    if (r <= 0) continue;
    const ssize_t n = ::read(fds[0], buf, sizeof buf);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    reply.append(buf, static_cast<std::size_t>(n));
    if (reply.size() > limits.memory_bytes) {
      too_big = true;
      break;
    }
  }
  ::close(fds[0]);
  if (timed_out || too_big) ::kill(pid, SIGKILL);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  if (timed_out)
    throw Error(name + ": the assimp import did not finish within " + std::to_string(limits.seconds) +
                " s (a malformed file?)");
  if (too_big) throw Error(name + ": the assimp import returned more data than its memory limit");
  if (WIFSIGNALED(status))
    throw Error(name + ": assimp crashed reading the file (signal " + std::to_string(WTERMSIG(status)) +
                ", " + ::strsignal(WTERMSIG(status)) + "); the file is probably malformed");
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0)
    throw Error(name + ": the assimp import failed (exit status " + std::to_string(WEXITSTATUS(status)) +
                ")");
  if (reply.empty()) throw Error(name + ": the assimp import returned nothing");
  if (reply[0] == 'E') throw Error(name + ": " + reply.substr(1));
  std::uint64_t counts[2] = {0, 0};
  if (reply[0] != 'M' || reply.size() < 1 + sizeof counts)
    throw Error(name + ": the assimp import returned a malformed answer");
  std::memcpy(counts, reply.data() + 1, sizeof counts);
  const std::uint64_t available = reply.size() - 1 - sizeof counts;
  const std::uint64_t vbytes =
      checked_bytes(counts[0], 3 * sizeof(double), available, file, "assimp's vertex count");
  const std::uint64_t fbytes =
      checked_bytes(counts[1], 3 * sizeof(std::int32_t), available - vbytes, file, "assimp's face count");
  if (vbytes + fbytes != available) throw Error(name + ": the assimp import returned a malformed answer");
  mesh_text::MeshBuilder mesh;
  mesh.xyz.resize(3 * counts[0]);
  std::memcpy(mesh.xyz.data(), reply.data() + 1 + sizeof counts, vbytes);
  mesh.tri.resize(3 * counts[1]);
  std::memcpy(mesh.tri.data(), reply.data() + 1 + sizeof counts + vbytes, fbytes);
  mesh.finish(file, V, F);
}

}  // namespace shape
