#pragma once
// The I/O layer's errors: a file that cannot be read or written (exit code 1 at the command line), and
// among them a checkpoint that cannot be used: unreadable, of another format, or not of the run it is to
// resume.
#include <stdexcept>
#include <string>

namespace ks {

class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

class CheckpointError : public IoError {
 public:
  using IoError::IoError;
};

}  // namespace ks
