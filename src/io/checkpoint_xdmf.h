#pragma once
// checkpoint-NNNNNNNNN.xdmf beside each checkpoint: its particles as one point set at the checkpoint's
// time, every particle array it holds an attribute, so that ParaView opens a checkpoint as it opens the
// frames (docs/files.md).
#include <filesystem>

#include "io/checkpoint_hdf5.h"

namespace ks {

// The XDMF file of a checkpoint file: the same name, .xdmf.
std::filesystem::path checkpoint_xdmf_path(const std::filesystem::path& checkpoint_file);

// Writes checkpoint_xdmf_path(checkpoint_file) for `checkpoint`, as write_checkpoint wrote it there.
// Throws IoError.
template <int Dim>
void write_checkpoint_xdmf(const std::filesystem::path& checkpoint_file, const Checkpoint<Dim>& checkpoint);

}  // namespace ks
