#!/usr/bin/env python3
"""Runs `medspring pipeline` for one case of a cohort and records how it ended.

The case's log (the tool's standard output and error) goes to --log; --status gets a JSON
object: case, status ("ok" or "failed"), exit_status, error (the tool's "error:" line, if any),
seconds, and the pipeline's folder. It exits 0 either way, so one case's failure stops only that
case; the cohort table reports it and the workflow's last rule fails on it.
"""

import argparse
import json
import os
import subprocess
import sys
import time


def main():
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--case", required=True)
    p.add_argument("--medspring", required=True)
    p.add_argument("--out", required=True, help="the pipeline's output folder")
    p.add_argument("--status", required=True)
    p.add_argument("--log", required=True)
    p.add_argument("args", nargs=argparse.REMAINDER, help="-- then the pipeline's flags")
    a = p.parse_args()
    args = a.args[1:] if a.args[:1] == ["--"] else a.args
    os.makedirs(os.path.dirname(os.path.abspath(a.log)), exist_ok=True)
    command = [a.medspring, "pipeline", *args, "--out", a.out]
    start = time.monotonic()
    with open(a.log, "w") as log:
        log.write("$ " + " ".join(command) + "\n")
        log.flush()
        try:
            rc = subprocess.run(command, stdout=log, stderr=subprocess.STDOUT).returncode
        except OSError as e:
            log.write(f"error: {a.medspring}: cannot run it ({e})\n")
            rc = 127
    seconds = time.monotonic() - start
    error = ""
    with open(a.log) as log:
        for line in log:
            if line.startswith("error: "):
                error = line[len("error: "):].strip()
    status = {
        "case": a.case,
        "status": "ok" if rc == 0 else "failed",
        "exit_status": rc,
        "error": error if rc != 0 else "",
        "seconds": round(seconds, 2),
        "pipeline": a.out,
    }
    tmp = a.status + ".partial"
    with open(tmp, "w") as f:
        json.dump(status, f, indent=2)
        f.write("\n")
    os.replace(tmp, a.status)
    print(f"{a.case}: {status['status']}" + (f" ({error})" if error else ""), file=sys.stderr)


if __name__ == "__main__":
    main()
