"""The machine a generated doc was measured on, named the same way in every doc."""
import os
from pathlib import Path


def cpu_model(unknown="unknown"):
    """The CPU's model name from /proc/cpuinfo, or `unknown` where there is none."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return unknown


def cpu_description():
    """'MODEL, nproc N', as docs/calibration.md and docs/scaling.md print it."""
    return f"{cpu_model('unknown CPU')}, nproc {os.cpu_count()}"
