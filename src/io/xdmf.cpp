#include "io/xdmf.h"

#include <fmt/format.h>


#include "io/atomic_file.h"


namespace ks::xdmf {
namespace {

std::string dimensions(const Array& array) {
  return array.components == 1 ? fmt::format("{}", array.count)
                               : fmt::format("{} {}", array.count, array.components);
}

std::string hdf_item(const Array& array, const std::string& dims) {
  return fmt::format(
      R"(<DataItem Dimensions="{}" NumberType="{}" Precision="{}" Format="HDF">{}:{}</DataItem>)", dims,
      array.integer ? (array.is_unsigned ? "UInt" : "Int") : "Float", array.integer ? 4 : 8, array.file,
      array.dataset);
}

}  // namespace

std::string data_item(const Array& array) {
  if (array.records == 0) return hdf_item(array, dimensions(array));
  // The slab [record][0..count)[0..components): start, stride and count per axis of the whole dataset.
  const std::string whole = fmt::format("{} {}", array.records, dimensions(array));
  const std::string slab = array.components == 1 ? fmt::format("{} 0 1 1 1 {}", array.record, array.count)
                                                 : fmt::format("{} 0 0 1 1 1 1 {} {}", array.record,
                                                               array.count, array.components);
  return fmt::format(
      R"(<DataItem ItemType="HyperSlab" Dimensions="{}" Type="HyperSlab"><DataItem Dimensions="3 {}" Format="XML">{}</DataItem>{}</DataItem>)",
      dimensions(array), array.components == 1 ? 2 : 3, slab, hdf_item(array, whole));
}

std::string attribute(std::string_view name, const Array& array, int dimension) {
  const char* type = array.components == 1 ? "Scalar" : array.components == dimension ? "Vector" : "Matrix";
  return fmt::format(R"(        <Attribute Name="{}" AttributeType="{}" Center="Node">{}</Attribute>
)",
                     name, type, data_item(array));
}

std::string point_grid(std::string_view name, std::string_view time, const Array& positions,
                       const std::string& vertices, int dimension, const std::string& attributes) {
  return fmt::format(R"(      <Grid Name="{}" GridType="Uniform">{}
        <Topology TopologyType="Polyvertex" NumberOfElements="{}" NodesPerElement="1">{}</Topology>
        <Geometry GeometryType="{}">{}</Geometry>
{}      </Grid>
)",
                     name, time, positions.count, vertices, dimension == 2 ? "XY" : "XYZ",
                     data_item(positions), attributes);
}

std::string spatial_collection(std::string_view name, std::string_view time, const std::string& grids) {
  return fmt::format(R"(      <Grid Name="{}" GridType="Collection" CollectionType="Spatial">{}
{}      </Grid>
)",
                     name, time, grids);
}

std::string time_tag(double time) {
  return fmt::format(R"(<Time Value="{}"/>)", time);
}

std::string temporal_document(std::string_view name, const std::string& grids) {
  return fmt::format(R"(<?xml version="1.0" ?>
<!DOCTYPE Xdmf SYSTEM "Xdmf.dtd" []>
<Xdmf Version="3.0">
  <Domain>
    <Grid Name="{}" GridType="Collection" CollectionType="Temporal">
{}    </Grid>
  </Domain>
</Xdmf>
)",
                     name, grids);
}

void write_document(const std::filesystem::path& file, const std::string& text) {
  write_file_atomically(file, text);
}

}  // namespace ks::xdmf
