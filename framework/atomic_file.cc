#include "framework/atomic_file.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <string>

#include "framework/error.h"

namespace pemcal {

namespace fs = std::filesystem;

namespace {

std::string FolderOf(const std::string& path) {
  const std::string parent = fs::path(path).parent_path().string();
  return parent.empty() ? "." : parent;
}

std::string TempPathFor(const std::string& path) {
  return path + ".tmp." + std::to_string(static_cast<long>(::getpid()));
}

// The file that is actually replaced: a symbolic link is followed, so that
// the link stays and its target gets the new contents.
std::string Target(const std::string& path) {
  std::error_code ec;
  if (fs::is_symlink(path, ec)) {
    const fs::path resolved = fs::weakly_canonical(path, ec);
    if (!ec) return resolved.string();
  }
  return path;
}

// What is wrong with `path` as an output file name, or "" if nothing is.
std::string NotAFileName(const std::string& path) {
  if (path.empty()) return "output path is empty";
  if (fs::path(path).filename().empty()) return path + ": names a folder; expected a file name";
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::is_directory(st)) return path + ": is a folder; expected a file name for the output";
  if (fs::exists(st) && !fs::is_regular_file(st)) {
    return path +
           ": exists and is not a regular file (a device, pipe or socket); expected a file "
           "name for the output";
  }
  return "";
}

// The deepest folder of `folder` (itself or an ancestor) that exists.
fs::path ExistingAncestor(const fs::path& folder) {
  fs::path p = folder;
  std::error_code ec;
  while (!p.empty() && !fs::exists(p, ec)) p = p.parent_path();
  return p.empty() ? fs::path(".") : p;
}

}  // namespace

void WriteFileAtomically(const std::string& requested_path, const std::string& contents) {
  const std::string path = Target(requested_path);
  if (const std::string problem = NotAFileName(path); !problem.empty()) throw Error(problem);
  const std::string folder = FolderOf(path);
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) {
    fs::create_directories(folder, ec);
    if (ec) {
      throw Error(path + ": cannot create the output folder '" + folder + "' (" + ec.message() +
                  ")");
    }
  }
  const std::string tmp = TempPathFor(path);
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) {
    throw Error(path + ": cannot write the output file (folder '" + folder +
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

void CheckWritable(const std::string& requested_path) {
  const std::string path = Target(requested_path);
  if (const std::string problem = NotAFileName(path); !problem.empty()) throw Error(problem);
  const std::string folder = FolderOf(path);
  std::error_code ec;
  if (fs::is_directory(folder, ec)) {
    // Creating (and removing) the temporary file is the only reliable test:
    // permissions alone do not tell, e.g. for root or special file systems.
    const std::string tmp = TempPathFor(path);
    std::FILE* f = std::fopen(tmp.c_str(), "wb");
    if (!f) {
      throw Error(path + ": cannot write the output file (folder '" + folder +
                  "': " + std::strerror(errno) + ")");
    }
    std::fclose(f);
    std::remove(tmp.c_str());
    return;
  }
  // The folder is missing: WriteFileAtomically will create it. Nothing is
  // created now (a run that fails later leaves no empty folders behind);
  // instead a probe folder is made and removed in the deepest existing one.
  const fs::path ancestor = ExistingAncestor(folder);
  if (!fs::is_directory(ancestor, ec)) {
    throw Error(path + ": cannot create the output folder '" + folder + "' ('" + ancestor.string() +
                "' is a file, not a folder)");
  }
  const fs::path probe =
      ancestor / (".pemcal_probe." + std::to_string(static_cast<long>(::getpid())));
  if (::mkdir(probe.c_str(), 0700) != 0) {
    throw Error(path + ": cannot create the output folder '" + folder + "' (in '" +
                ancestor.string() + "': " + std::strerror(errno) + ")");
  }
  ::rmdir(probe.c_str());
}

}  // namespace pemcal
