#pragma once
// Scalar and string attributes of HDF5 objects: what makes kickscope's files self-describing
// (`h5dump -A` shows them). Throw H5::Exception, which the writers turn into IoError.
#include <H5Cpp.h>

#include <algorithm>
#include <string>

namespace ks {

inline void write_string(H5::H5Object& object, const std::string& name, const std::string& value) {
  const H5::StrType type(H5::PredType::C_S1, std::max<std::size_t>(value.size(), 1));
  object.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, value);
}

inline std::string read_string(const H5::H5Object& object, const std::string& name) {
  const H5::Attribute attribute = object.openAttribute(name);
  std::string value;
  attribute.read(attribute.getStrType(), value);
  return value;
}

template <class T>
void write_scalar(H5::H5Object& object, const std::string& name, const H5::PredType& type, T value) {
  object.createAttribute(name, type, H5::DataSpace(H5S_SCALAR)).write(type, &value);
}

template <class T>
T read_scalar(const H5::H5Object& object, const std::string& name, const H5::PredType& type) {
  T value{};
  object.openAttribute(name).read(type, &value);
  return value;
}

}  // namespace ks
