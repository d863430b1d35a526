#!/usr/bin/env python3
"""The container image builds as the run command does, from the sources alone (issue #6).

No Docker engine runs where the tests do, so this checks the files the image is made from:
docker/Dockerfile builds with scripts/build.sh (the build scripts/run.sh runs), copies into the
runtime stage only what that build produces, and .dockerignore keeps out of the build context
everything .gitignore keeps out of a clone (a local build tree's CMakeCache.txt names this
checkout's path, and would break the image's cmake configure).
"""
import re
import sys
from pathlib import Path

root = Path(sys.argv[1] if len(sys.argv) > 1 else Path(__file__).resolve().parents[2])
failures = []


def check(ok, message):
    if not ok:
        failures.append(message)


dockerfile = (root / "docker/Dockerfile").read_text()
run = (root / "scripts/run.sh").read_text()
build = (root / "scripts/build.sh").read_text()
runs = [" ".join(m.split()) for m in re.findall(r"^RUN (.*(?:\\\n.*)*)", dockerfile, re.M)]

check(any("./scripts/build.sh" in r for r in runs), "the Dockerfile does not RUN ./scripts/build.sh")
check(re.search(r"^\./scripts/build\.sh$", run, re.M), "scripts/run.sh does not run ./scripts/build.sh")
check(not any("cmake" in r for r in runs), "the Dockerfile runs cmake itself: use scripts/build.sh")

# What the runtime stage copies from the build stage must be what scripts/build.sh makes.
for source in re.findall(r"^COPY --from=build /src/(\S+)", dockerfile, re.M):
    if source.startswith("build/"):
        target = Path(source).name
        check(re.search(rf"--target [^\n]*\b{re.escape(target)}\b", build),
              f"the image copies {source}, which scripts/build.sh does not build")
    elif source == "clients/web/dist":
        check("build-web.sh" in build, "the image copies the viewer, scripts/build.sh does not build it")
    else:
        check((root / source).exists(), f"the image copies {source}, which is not in the sources")

ignored = [l.strip() for l in (root / ".dockerignore").read_text().splitlines()
           if l.strip() and not l.startswith("#")]


def covered(pattern):
    """Whether a .gitignore pattern is kept out by some .dockerignore line."""
    p = pattern.strip("/")
    for d in ignored:
        d = d.rstrip("/")
        if d in (p, "**/" + p) or (d.endswith("*/") and p.startswith(d[:-2])):
            return True
        if d.endswith("*") and p.startswith(d[:-1]):
            return True
    return False


for line in (root / ".gitignore").read_text().splitlines():
    line = line.strip()
    if line and not line.startswith("#"):
        check(covered(line), f".gitignore's {line!r} is not in .dockerignore")
check(".git" in ignored, ".dockerignore does not keep .git out")

for f in failures:
    print("check_image:", f)
print("check_image: %s" % ("FAILED" if failures else "ok: the image builds with scripts/build.sh"))
sys.exit(1 if failures else 0)
