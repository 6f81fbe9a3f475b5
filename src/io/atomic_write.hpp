#pragma once
// Writing a set of files into a folder so that they appear complete and
// together, or not at all: each goes to a temporary file that is synced and
// then renamed; on any failure the temporaries, the files already renamed
// and the folders this call created are removed again.

#include <string>
#include <utility>
#include <vector>

namespace hitchpilot::io {

/// (file name inside dir, content). Throws std::runtime_error naming the path.
void write_files_atomically(const std::string& dir, const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace hitchpilot::io
