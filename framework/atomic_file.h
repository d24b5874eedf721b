// Writing result files so that nothing already on disk is lost or
// half-written: the text goes to a temporary file in the same folder, which
// is flushed and then renamed over the target (rename is atomic on POSIX).
#ifndef PEMCAL_FRAMEWORK_ATOMIC_FILE_H_
#define PEMCAL_FRAMEWORK_ATOMIC_FILE_H_

#include <string>

namespace pemcal {

/// Replaces `path` with `contents`, creating its folder if it is missing;
/// throws Error (naming the path and the system's reason) if the folder is
/// not writable or `path` is a folder, device or pipe. A symbolic link is
/// followed (its target gets the contents). On failure the old file, if
/// any, is untouched and no temporary file is left behind.
void WriteFileAtomically(const std::string& path, const std::string& contents);

/// Throws Error if WriteFileAtomically(path, ...) would fail for a reason
/// known now: `path` is a folder, device or pipe, its folder is not writable,
/// or a missing folder could not be created. Creates nothing (checked before
/// long work starts, so that the user learns early).
void CheckWritable(const std::string& path);

}  // namespace pemcal

#endif  // PEMCAL_FRAMEWORK_ATOMIC_FILE_H_
