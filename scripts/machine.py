"""What the report generators (benchmarks_md.py, bench_server_md.py, reliability_md.py) say about
the machine a run happened on."""
import os
import platform
import subprocess


def cpu_model():
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown"


def compiler(command="c++"):
    try:
        return subprocess.run([command, "--version"], capture_output=True,
                              text=True).stdout.splitlines()[0]
    except (OSError, IndexError):
        return "unknown"


def cores():
    return os.cpu_count() or 1


def busy(load_averages):
    """Whether any of the 1-minute load averages given ("0.52 0.40 0.31" strings) exceeded the
    cores: then timings measure contention as much as the code."""
    return max(float(a.split()[0]) for a in load_averages) > cores()


def replace_section(path, begin, end, section):
    """Replaces the text between the markers `begin` and `end` (inclusive) of the file at `path`
    with `section`, appending it when the markers are missing; creates the file if needed."""
    text = open(path).read() if os.path.exists(path) else ""
    if begin in text and end in text:
        a = text.index(begin)
        b = text.index(end) + len(end)
        if b < len(text) and text[b] == "\n":
            b += 1
        text = text[:a] + section + text[b:]
    else:
        text = text + ("" if text.endswith("\n") or not text else "\n") + "\n" + section
    with open(path, "w") as f:
        f.write(text)
