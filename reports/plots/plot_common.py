"""What the kickscope plots share: matplotlib without a display, and the exit code 3 when it is missing
(reports/python_plots.cpp turns that into a message naming the package)."""
import sys

try:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: F401  (re-exported)
except ImportError:
    sys.stderr.write("matplotlib is missing: apt-get install python3-matplotlib\n")
    sys.exit(3)

# Reruns give the same files: no date or software version in the PNG's metadata.
PNG_METADATA = {"Software": None}


def save(figure, path):
    figure.savefig(path, dpi=110, metadata=PNG_METADATA)
    plt.close(figure)
