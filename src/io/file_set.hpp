#pragma once
// Replacing a set of files as one: the run folder's trace, summary and
// scenario, a sweep's tables, plot's figures. Readers must never find a new
// trace beside an old summary, nor lose the previous run to a failed rename.

#include <filesystem>
#include <system_error>
#include <vector>

namespace hitchpilot::io::detail {

/// A finished file and the name it is to have, in the same folder tree
/// (one file system: a rename, never a copy).
struct FileMove {
  std::filesystem::path from, to;
};

/// The rename the set is made with, and the hard link that keeps a replaced
/// file (::link's contract: 0, or -1 and errno); a test passes ones that fail
/// on cue. Null: the system's.
using RenameFn = void (*)(const std::filesystem::path& from, const std::filesystem::path& to,
                          std::error_code& ec);
using LinkFn = int (*)(const char* existing, const char* new_name);
struct FileSetOps {
  RenameFn rename = nullptr;
  LinkFn link = nullptr;
};

/// Renames every `from` onto its `to`, all or none, inside one held section
/// (an interrupt waits until the set is whole or undone).
///
/// Each file a move replaces is kept under a second name (`TO.old.<pid>`,
/// or `.old.<pid>.<n>` when that is taken; `.hitchpilot-old.<pid>[.<n>]`
/// beside it where that name would be too long; a hard link, a copy where the
/// file system has none) until the set is whole. If a move fails, the moves done
/// are undone: the files they replaced are put back, the new ones removed,
/// so the folder is as it was. Throws std::runtime_error naming the file; if
/// a put-back fails too, the message says where that earlier file is kept (its
/// only copy; the new file is removed, so no set mixes two runs). A folder at
/// a `to` is refused before anything moves. On failure the `from` files not
/// yet moved are left where they are, for their owner to remove.
void move_all_or_none(const std::vector<FileMove>& moves, const FileSetOps& ops = {});

}  // namespace hitchpilot::io::detail
