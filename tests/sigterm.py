"""A ``hybrid`` command in a process of its own, stopped by SIGTERM once it is stepping (as a batch
system ends a job), shared by the resume tests."""

import os
import signal
import subprocess
import sys
import threading
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def terminate_when_running(argv: list, cwd: Path, marker: str) -> tuple[int, Path]:
    """Run ``python -m hybrid.cli ARGV`` in ``cwd``, send SIGTERM when a stderr line contains ``marker``
    (its progress bar: the run is inside its signal guard), and check exit 143 with the one line naming
    the step and the checkpoint.  Returns that step and the checkpoint's path."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.Popen([sys.executable, "-m", "hybrid.cli", *argv], cwd=cwd, env=env,
                            stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    lines, running = [], threading.Event()

    def read():
        for line in proc.stderr:
            lines.append(line)
            if marker in line:
                running.set()
        running.set()

    reader = threading.Thread(target=read, daemon=True)
    reader.start()
    assert running.wait(300), "the run did not start"
    proc.send_signal(signal.SIGTERM)
    assert proc.wait(300) == 143, "".join(lines)
    reader.join(10)
    last = lines[-1].strip()
    assert last.startswith("hybrid: terminated (SIGTERM); step ") and "(--restart starts over)" in last, lines
    return int(last.split("step ")[1].split()[0]), Path(last.split("in the checkpoint ")[1].split(";")[0])
