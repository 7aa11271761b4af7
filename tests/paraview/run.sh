#!/bin/sh
# ctest's ParaView check (check_xdmf.py) under pvpython; exit 77, which ctest reports as skipped, where
# python3-paraview or python3-h5py is missing (scripts/install-deps.sh installs both).
# usage: run.sh KICKSCOPE WORK_DIR
if ! command -v pvpython > /dev/null; then
  echo "skipped: pvpython not found (Debian's python3-paraview)"
  exit 77
fi
if ! pvpython -c "import h5py" > /dev/null 2>&1; then
  echo "skipped: pvpython cannot import h5py (Debian's python3-h5py)"
  exit 77
fi
exec pvpython "$(dirname "$0")/check_xdmf.py" "$@"
