#pragma once
// Files written whole or not at all, and made durable: what a run leaves behind when it is killed, or when
// the disk fills, is the old file or the new one, never a part of one under the final name.
#include <filesystem>
#include <string_view>

namespace ks {

// Writes `bytes` to FILE.tmp, syncs it to the disk (fsync), renames it over `file` and syncs the folder.
// On any failure (a full disk, a missing folder) the temporary file is removed and IoError says why.
void write_file_atomically(const std::filesystem::path& file, std::string_view bytes);

// Syncs what the kernel holds of `file` to the disk (fsync). Throws IoError.
void sync_file(const std::filesystem::path& file);

}  // namespace ks
