#pragma once
// Bad input to a report or a render (a folder that is no run, an unknown baseline): exit code 2.
#include <stdexcept>
#include <string>

namespace ks {

class ReportInputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace ks
