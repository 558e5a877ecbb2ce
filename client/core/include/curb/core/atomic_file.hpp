// Writes that must not lose data: a file is written whole to a temporary file beside it, flushed
// to disk, and renamed over the target, so that a reader (or a process killed at any moment)
// sees either the old content or the new one, never a part. Used by every writer of a model
// directory, of `--json` / `--out` / `--details` outputs and of training checkpoints.
#pragma once

#include <functional>
#include <string>

#include "curb/core/status.hpp"

namespace curb {

/// Replaces `path` with `contents` atomically (same directory, rename(2)). kNotFound when the
/// directory does not exist or cannot be written, kDataLoss when writing or flushing fails
/// (the temporary file is removed then); the message names the path.
Status WriteFileAtomically(const std::string& path, const std::string& contents);

/// The same for a writer that produces the file itself: `write` gets the temporary path and
/// must leave the complete file there (e.g. a library's save-to-path call); it is then flushed
/// to disk and renamed over `path`. A non-OK status from `write` is returned as is (the
/// temporary file removed).
Status ReplaceFileAtomically(const std::string& path, const std::function<Status(const std::string& tmp)>& write);

/// The temporary path ReplaceFileAtomically uses for `path` in this process ("<path>.tmp.<pid>").
std::string TemporaryPathFor(const std::string& path);

}  // namespace curb
