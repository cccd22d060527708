#!/usr/bin/env python3
"""The translation units scripts/tidy.sh hands to clang-tidy, as a compile database of their own.

usage: tidy_units.py ROOT BUILD_DIR OUT_DIR [CHANGED_FILE...]

Writes OUT_DIR/compile_commands.json and prints its sources, one per line, relative to ROOT:
the project's own sources in BUILD_DIR/compile_commands.json (generated moc and autogen files
left out), with each CMake unity batch (app/'s nfbench, compiled four files at a time) replaced
by one entry per source it includes, on the batch's command line. clang-tidy given the batch
file would report nothing from the included .cpp files (HeaderFilterRegex admits headers only),
and given app/cmd_run.cpp alone it would guess the flags of the nearest file in the database.

With CHANGED_FILE arguments (paths relative to ROOT), only the units whose source is one of them
or includes one of them: the includes are ninja's record of the last build (`ninja -t deps`), so
the tree must have been built. A unit ninja has no record of is kept.
"""

import json
import os
import re
import shlex
import subprocess
import sys

TIDY_DIRS = ("app", "ui", "core", "estimation", "input", "hal", "database", "bench", "tests", "benchmarks")


def object_of(entry):
    args = shlex.split(entry["command"]) if "command" in entry else entry["arguments"]
    return os.path.normpath(os.path.join(entry["directory"], args[args.index("-o") + 1]))


def ninja_deps(build_dir):
    """Object file (absolute) -> the absolute paths of everything it was compiled from."""
    try:
        out = subprocess.run(["ninja", "-C", build_dir, "-t", "deps"], check=True, capture_output=True,
                             text=True).stdout
    except (OSError, subprocess.CalledProcessError):
        return {}
    deps, current = {}, None
    for line in out.splitlines():
        if not line.strip():
            current = None
        elif not line.startswith(" "):
            current = os.path.normpath(os.path.join(build_dir, line.split(":", 1)[0]))
            deps[current] = set()
        elif current is not None:
            deps[current].add(os.path.normpath(os.path.join(build_dir, line.strip())))
    return deps


def main():
    root, build_dir, out_dir = (os.path.abspath(a) for a in sys.argv[1:4])
    changed = {os.path.normpath(os.path.join(root, f)) for f in sys.argv[4:]}
    incremental = len(sys.argv) > 4
    with open(os.path.join(build_dir, "compile_commands.json"), encoding="utf-8") as f:
        database = json.load(f)
    deps = ninja_deps(build_dir) if incremental else {}
    ours = re.compile("^" + re.escape(root) + "/(" + "|".join(TIDY_DIRS) + ")/")
    units = []
    for entry in database:
        source = os.path.normpath(os.path.join(entry["directory"], entry["file"]))
        if "/Unity/" in source and source.startswith(build_dir + "/"):
            with open(source, encoding="utf-8") as batch:
                members = re.findall(r'^#include "(.*)"$', batch.read(), re.M)
            for member in members:
                unit = dict(entry, file=member)
                if "command" in unit:
                    unit["command"] = entry["command"].replace(entry["file"], member)
                else:
                    unit["arguments"] = [member if a == entry["file"] else a for a in entry["arguments"]]
                units.append((unit, entry, set(members) - {member}))
        elif ours.match(source):
            units.append((entry, entry, set()))
    chosen = []
    for unit, compiled, siblings in units:
        if incremental:
            # A batch's record lists every member's includes; a member is not picked for its siblings.
            inputs = deps.get(object_of(compiled))
            if inputs is not None and not (inputs - siblings) & changed:
                continue
        chosen.append(unit)
    os.makedirs(out_dir, exist_ok=True)
    with open(os.path.join(out_dir, "compile_commands.json"), "w", encoding="utf-8") as f:
        json.dump(chosen, f, indent=1)
    for unit in chosen:
        print(os.path.relpath(unit["file"], root))


if __name__ == "__main__":
    main()
