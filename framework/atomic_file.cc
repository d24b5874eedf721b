#include "framework/atomic_file.h"

#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <string>

#include "framework/error.h"

namespace pemcal {

namespace {

std::string FolderOf(const std::string& path) {
  const auto slash = path.find_last_of('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return path.substr(0, slash);
}

std::string TempPathFor(const std::string& path) {
  return path + ".tmp." + std::to_string(static_cast<long>(::getpid()));
}

}  // namespace

void WriteFileAtomically(const std::string& path, const std::string& contents) {
  if (path.empty()) throw Error("output path is empty");
  const std::string tmp = TempPathFor(path);
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) {
    throw Error(path + ": cannot write the output file (folder '" + FolderOf(path) +
                "': " + std::strerror(errno) + ")");
  }
  const bool wrote = std::fwrite(contents.data(), 1, contents.size(), f) == contents.size();
  const bool flushed = std::fflush(f) == 0 && ::fsync(::fileno(f)) == 0;
  const int saved_errno = errno;
  const bool closed = std::fclose(f) == 0;
  if (!wrote || !flushed || !closed) {
    std::remove(tmp.c_str());
    throw Error(path + ": writing the output failed (" + std::strerror(saved_errno) + ")");
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    throw Error(path + ": cannot replace the output file (" + std::strerror(e) + ")");
  }
}

void CheckWritable(const std::string& path) {
  if (path.empty()) throw Error("output path is empty");
  // Creating (and removing) the temporary file is the only reliable test:
  // permissions alone do not tell, e.g. for root or special file systems.
  const std::string tmp = TempPathFor(path);
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) {
    throw Error(path + ": cannot write the output file (folder '" + FolderOf(path) +
                "': " + std::strerror(errno) + ")");
  }
  std::fclose(f);
  std::remove(tmp.c_str());
}

}  // namespace pemcal
