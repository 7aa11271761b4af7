#!/usr/bin/env python3
"""The layers include only the layers below them (docs/architecture.md, "Layers").

Every #include "..." of the project's own headers in each layer's folder must name a layer that layer may
use. Exit 1, listing each offending include, when one does not."""
import pathlib
import re
import sys

ROOT = pathlib.Path(sys.argv[1] if len(sys.argv) > 1 else ".")

# folder -> (the layer an include path starts with, ...) that its files may include
MAY_USE = {
    "src/log": {"log"},
    "src/engine": {"engine"},
    "src/io": {"engine", "io"},
    "probes": {"engine", "probes"},
    "src/run": {"engine", "io", "probes", "run", "log"},
    "replay": {"engine", "io", "probes", "run", "replay", "log"},
    "reports": {"engine", "io", "reports"},
    "sweep": {"engine", "io", "reports", "sweep", "log"},
    "check": {"engine", "io", "sweep", "check", "log"},
    "src/cli": {"engine", "io", "probes", "run", "replay", "reports", "sweep", "check", "log"},
    "bench": {"engine", "io", "probes", "run"},
}
LAYER_OF_INCLUDE = re.compile(r'^\s*#\s*include\s+"([a-z_]+)/')

def main() -> int:
    bad = []
    for folder, allowed in MAY_USE.items():
        for path in sorted((ROOT / folder).rglob("*")):
            if path.suffix not in (".h", ".cpp"):
                continue
            for number, line in enumerate(path.read_text().splitlines(), 1):
                match = LAYER_OF_INCLUDE.match(line)
                if match and match.group(1) not in allowed:
                    bad.append(f"{path.relative_to(ROOT)}:{number}: {line.strip()} "
                               f"({folder} may use {', '.join(sorted(allowed))})")
    for line in bad:
        print(line)
    print(f"{len(bad)} include(s) reach a layer above" if bad else "every include stays within its layer's reach")
    return 1 if bad else 0

if __name__ == "__main__":
    sys.exit(main())
