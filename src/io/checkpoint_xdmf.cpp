#include "io/checkpoint_xdmf.h"

#include <fmt/format.h>

#include <type_traits>

#include "io/xdmf.h"

namespace ks {

std::filesystem::path checkpoint_xdmf_path(const std::filesystem::path& checkpoint_file) {
  std::filesystem::path file = checkpoint_file;
  return file.replace_extension(".xdmf");
}

template <int Dim>
void write_checkpoint_xdmf(const std::filesystem::path& checkpoint_file, const Checkpoint<Dim>& checkpoint) {
  const std::string file = checkpoint_file.filename().string();
  const std::size_t count = checkpoint.particles.size();
  std::string attributes;
  checkpoint.particles.for_each_typed_array([&](const char* name, const auto& array) {
    using T = typename std::decay_t<decltype(array)>::value_type;
    if (array.empty() || std::string_view(name) == "position") return;
    const bool ids = std::is_same_v<T, std::uint32_t>;
    const int components = ids ? 1 : static_cast<int>(sizeof(T) / sizeof(double));
    // /particles/NAME is [count][components] even for one component (write_checkpoint).
    attributes += xdmf::attribute(name,
                                  {.file = file,
                                   .dataset = std::string("/particles/") + name,
                                   .count = count,
                                   .components = components,
                                   .integer = ids,
                                   .is_unsigned = ids},
                                  Dim);
  });
  // The ids are a permutation of 0..count-1 (seeding numbers the particles in order, none is ever added
  // or removed): a polyvertex with one vertex a particle.
  const std::string vertices = xdmf::data_item(
      {.file = file, .dataset = "/particles/id", .count = count, .integer = true, .is_unsigned = true});
  const std::string grid = xdmf::point_grid(
      fmt::format("step_{:09d}", checkpoint.clock.step), xdmf::time_tag(checkpoint.clock.time),
      {.file = file, .dataset = "/particles/position", .count = count, .components = Dim}, vertices, Dim,
      attributes);
  xdmf::write_document(checkpoint_xdmf_path(checkpoint_file), xdmf::temporal_document("checkpoint", grid));
}

template void write_checkpoint_xdmf<2>(const std::filesystem::path&, const Checkpoint<2>&);
template void write_checkpoint_xdmf<3>(const std::filesystem::path&, const Checkpoint<3>&);

}  // namespace ks
