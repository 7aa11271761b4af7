// The MPI sweep: rank 0 keeps the index and hands out one run at a time to whichever rank asks next
// (runs differ in cost by orders of magnitude, so a fixed split would leave ranks idle); every other
// rank runs what it is given as a child `kickscope run` and reports how it ended. The run folders must
// be on a file system all ranks see (rank 0 reads the summaries).
#include <mpi.h>

#include <array>
#include <cstdio>
#include <thread>

#include "io/io_error.h"
#include "log/log.h"
#include "sweep/progress_line.h"
#include "sweep/run_process.h"
#include "sweep/sweep.h"
#include "sweep/sweep_index.h"

namespace ks {
namespace {

constexpr int kReportTag = 1;  // worker -> rank 0: {run index or -1 for none yet, exit code, signal, wall s}
constexpr int kWorkTag = 2;    // rank 0 -> worker: the run index, -1 when there is no more work
using Report = std::array<double, 4>;

int coordinate(const SweepMatrix& matrix, const SweepOptions& options, int ranks) {
  SweepIndex index(matrix, options.out_dir,
                   {{"mode", "mpi"}, {"ranks", ranks}, {"threads", options.threads}});
  index.write(true);
  SweepProgressLine progress(options.progress);
  auto next = index.to_run().begin();
  int workers_left = ranks - 1;
  while (workers_left > 0) {
    int arrived = 0;
    MPI_Status status;
    MPI_Iprobe(MPI_ANY_SOURCE, kReportTag, MPI_COMM_WORLD, &arrived, &status);
    if (!arrived) {
      progress.show(index.progress(ranks - 1));
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    Report report;
    MPI_Recv(report.data(), 4, MPI_DOUBLE, status.MPI_SOURCE, kReportTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (report[0] >= 0) {
      index.finished(static_cast<std::size_t>(report[0]),
                     {static_cast<int>(report[1]), static_cast<int>(report[2]), report[3]});
      index.write(false);
    }
    int work = -1;
    if (next != index.to_run().end()) {
      work = static_cast<int>(*next++);
      index.started(static_cast<std::size_t>(work));
    } else {
      --workers_left;
    }
    MPI_Send(&work, 1, MPI_INT, status.MPI_SOURCE, kWorkTag, MPI_COMM_WORLD);
  }
  progress.finish();
  return finish_sweep(index, options);
}

void work(const SweepMatrix& matrix, const SweepOptions& options) {
  Report report = {-1, 0, 0, 0};
  while (true) {
    MPI_Send(report.data(), 4, MPI_DOUBLE, 0, kReportTag, MPI_COMM_WORLD);
    int run = -1;
    MPI_Recv(&run, 1, MPI_INT, 0, kWorkTag, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
    if (run < 0) return;
    const std::filesystem::path run_dir = options.out_dir / "runs" / matrix.runs[run].name;
    RunProcessOutcome outcome;
    try {
      outcome = RunProcess(matrix, matrix.runs[run], run_dir, options.threads).wait();
    } catch (const IoError& error) {
      logger().error("sweep: run {}: {}", matrix.runs[run].name, error.what());
      outcome.exit_code = 1;  // the run could not start: a failure rank 0 records like any other
    }
    report = {static_cast<double>(run), static_cast<double>(outcome.exit_code),
              static_cast<double>(outcome.signal), outcome.wall_seconds};
  }
}

}  // namespace

int run_sweep_mpi(const SweepMatrix& matrix, const SweepOptions& options) {
  MPI_Init(nullptr, nullptr);
  int rank = 0, ranks = 1;
  MPI_Comm_rank(MPI_COMM_WORLD, &rank);
  MPI_Comm_size(MPI_COMM_WORLD, &ranks);
  int code = 0;
  if (ranks == 1) {
    code = run_sweep(matrix, options);  // no other rank to hand runs to: rank 0 runs them itself
  } else if (rank == 0) {
    try {
      code = coordinate(matrix, options, ranks);
    } catch (const std::exception& error) {
      // Without rank 0 the workers would wait for ever: end the whole job.
      logger().error("sweep: {}", error.what());
      MPI_Abort(MPI_COMM_WORLD, 1);
    }
  } else {
    work(matrix, options);
  }
  MPI_Finalize();
  return code;
}

}  // namespace ks
