#pragma once
#include <filesystem>
#include <string>

namespace pendulum::base {

// Writes `text` to `path` atomically (temporary file in the same folder, fsync, rename); throws
// std::runtime_error naming the file.
void write_file_atomically(const std::filesystem::path& path, const std::string& text);

}  // namespace pendulum::base
