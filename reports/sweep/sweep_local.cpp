// The local sweep: `jobs` child runs at a time, the next started as soon as one ends.
#include <cstdio>
#include <map>
#include <thread>

#include "reports/sweep/progress_line.h"
#include "reports/sweep/run_process.h"
#include "reports/sweep/sweep.h"
#include "reports/sweep/sweep_index.h"

namespace ks {

int run_sweep(const SweepMatrix& matrix, const SweepOptions& options) {
  SweepIndex index(matrix, options.out_dir,
                   {{"mode", "local"}, {"jobs", options.jobs}, {"threads", options.threads}});
  index.write(true);
  SweepProgressLine progress(options.progress);
  std::map<std::size_t, RunProcess> running;
  auto next = index.to_run().begin();
  while (next != index.to_run().end() || !running.empty()) {
    while (next != index.to_run().end() && static_cast<int>(running.size()) < options.jobs) {
      running.emplace(*next, RunProcess(matrix, matrix.runs[*next], index.run_dir(*next), options.threads));
      index.started(*next);
      ++next;
    }
    bool any_finished = false;
    for (auto it = running.begin(); it != running.end();) {
      if (const auto outcome = it->second.poll()) {
        index.finished(it->first, *outcome);
        it = running.erase(it);
        any_finished = true;
      } else {
        ++it;
      }
    }
    if (any_finished) index.write(false);
    progress.show(index.progress(options.jobs));
    if (!any_finished) std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  progress.finish();
  return finish_sweep(index, options);
}

}  // namespace ks
