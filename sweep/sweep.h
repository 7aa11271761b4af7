#pragma once
// `kickscope sweep MATRIX --out DIR [--jobs N] [--threads T] [--mpi]`: every run of the matrix as a child
// `kickscope run`, N at a time on the local cores, or handed out one at a time to the ranks of an MPI
// job (rank 0 coordinates and keeps the index). Both write DIR/sweep.json and DIR/runs/NAME/.
#include <filesystem>

#include "sweep/sweep_matrix.h"

namespace ks {

struct SweepOptions {
  std::filesystem::path out_dir;
  int jobs = 1;           // runs at a time (local)
  int threads = 1;        // --threads of each run
  bool progress = false;  // a live progress line on stderr (for terminals)
};

// Returns the exit code: 0 when every run wrote its summary (whatever the physics did), 1 when a run
// failed. Throws IoError when the index cannot be written.
int run_sweep(const SweepMatrix& matrix, const SweepOptions& options);
class SweepIndex;
// The end of a sweep, local or under MPI: the index written, report.json and report.md of the runs that
// have a summary (`kickscope compare`'s), the closing line; returns the exit code.
int finish_sweep(SweepIndex& index, const SweepOptions& options);
// The same under mpirun: call from every rank; MPI is initialised and finalised inside. Rank 0 returns
// the sweep's exit code, the others 0.
int run_sweep_mpi(const SweepMatrix& matrix, const SweepOptions& options);

}  // namespace ks
