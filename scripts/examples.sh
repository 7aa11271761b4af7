#!/usr/bin/env bash
# Regenerate the example sweeps of reports/examples/ (its README.md says what they show):
#   reports/examples/dam_break_variants/        24 variants of the reference case, 1 s each, with the
#                                               pictures of two runs linked from its report
#   reports/examples/martin_moyce_resolutions/  Martin & Moyce's dam break at 2, 1 and 0.5 cm cells
# None of it is committed. A sweep reuses the runs already in its folder (keyed by the resolved scene), so a
# second call only redraws and compares again. A few minutes on two jobs.
#
# Environment: KICKSCOPE, the binary (default build/bin/kickscope, built first when missing);
#              JOBS, runs at a time (default 2).
set -euo pipefail
cd "$(dirname "$0")/.."

kickscope="${KICKSCOPE:-build/bin/kickscope}"
jobs="${JOBS:-2}"
if [[ ! -x "$kickscope" ]]; then
  bash scripts/build.sh --target kickscope
fi

variants=reports/examples/dam_break_variants
"$kickscope" sweep cases/sweeps/dam_break_variants.json --out "$variants" --jobs "$jobs"
# The baseline (APIC, quadratic B-spline, 15 kPa, tangent wave speed) and the one variant that kicks.
"$kickscope" render "$variants/runs/00_transfer-apic_kernel-bspline2_K-15000_wave_speed-tangent"
"$kickscope" render "$variants/runs/15_transfer-flip_kernel-gimp_K-150000_wave_speed-initial_K"
# Compare again, so that report.md links the pictures just drawn.
"$kickscope" compare "$variants"

"$kickscope" sweep cases/sweeps/martin_moyce_resolutions.json --out reports/examples/martin_moyce_resolutions \
  --jobs "$jobs"
