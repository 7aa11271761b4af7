#include <cstdio>

#include "log/log.h"
#include "reports/compare.h"
#include "reports/python_plots.h"
#include "sweep/sweep.h"
#include "sweep/sweep_index.h"

namespace ks {

int finish_sweep(SweepIndex& index, const SweepOptions& options) {
  index.write(true);
  if (index.summaries() > 0) {
    try {
      write_report({options.out_dir}, options.out_dir, {});
      std::printf("report: %s/report.json, report.md, report.html\n", options.out_dir.string().c_str());
    } catch (const PlotError& error) {  // the tables are written before the plot: keep them
      warn("sweep.plot_failed", "sweep: the report's plot failed: {}", error.what());
    }
  }
  std::fputs(index.closing_line().c_str(), stdout);
  return index.exit_code();
}

}  // namespace ks
