#pragma once
// The plots drawn with matplotlib: reports/plots/NAME.py run by Debian's python3 (python3-matplotlib).
#include <stdexcept>
#include <string>
#include <vector>

namespace ks {

// A plot that could not be drawn (no python3, no matplotlib, a failing script). Exit code 1.
class PlotError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Runs reports/plots/SCRIPT with `arguments` and waits for it; throws PlotError when it fails. The
// interpreter is $KICKSCOPE_PYTHON, else /usr/bin/python3 (where Debian's matplotlib is, whatever python3
// comes first on PATH), else python3 from PATH.
void run_plot_script(const std::string& script, const std::vector<std::string>& arguments);

}  // namespace ks
