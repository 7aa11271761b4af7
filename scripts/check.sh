#!/usr/bin/env bash
# Install what is missing, build, and run every regression expectation of cases/regression/ (the full
# tier: CI runs the short one), printing the table; exit 1 on a regression.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/install-deps.sh
bash scripts/build.sh
build/bin/kickscope check cases/regression --tier "${1:-full}" --jobs "$(nproc)" --out runs/check
