// The local sweep: `jobs` child runs at a time, the next started as soon as one ends.
#include <cstdio>

#include "sweep/progress_line.h"
#include "sweep/run_process.h"
#include "sweep/sweep.h"
#include "sweep/sweep_index.h"

namespace ks {

int run_sweep(const SweepMatrix& matrix, const SweepOptions& options) {
  SweepIndex index(matrix, options.out_dir,
                   {{"mode", "local"}, {"jobs", options.jobs}, {"threads", options.threads}});
  index.write(true);
  SweepProgressLine progress(options.progress);
  run_children(
      index.to_run(), options.jobs,
      [&](std::size_t run) {
        RunProcess child(matrix, matrix.runs[run], index.run_dir(run), options.threads);
        index.started(run);
        return child;
      },
      [&](std::size_t run, const RunProcessOutcome& outcome) { index.finished(run, outcome); },
      [&](bool any_finished) {
        if (any_finished) index.write(false);
        progress.show(index.progress(options.jobs));
      });
  progress.finish();
  return finish_sweep(index, options);
}

}  // namespace ks
