#pragma once
// Warnings for a person: accepted input they should know of. The one place every warning goes through, so
// that a logger can take them over.
#include <cstdio>
#include <string>

namespace ks {

// Prints "kickscope: warning: MESSAGE" on stderr.
inline void warn(const std::string& message) {
  std::fprintf(stderr, "kickscope: warning: %s\n", message.c_str());
}

}  // namespace ks
