#!/usr/bin/env python3
"""Fails when a library file includes a header of a later layer (docs/architecture.md, "Layers").

The layers, in order: core, model, sim, analysis, config, output, workflows. A file under
src/dfmrac/<layer>/ may include headers of its own layer and of the layers before it; a public
header (include/dfmrac/NAME.hpp) belongs to the layer of src/dfmrac/*/NAME.cpp. A public header
must not include an internal one (under src/), since only include/ is installed."""
import os
import re
import sys

ORDER = ["core", "model", "sim", "analysis", "config", "output", "workflows"]
HEADER_ONLY = {"dynamics": "model", "error": "core", "version": "core"}  # public, with no .cpp


def main(root):
    src = os.path.join(root, "src", "dfmrac")
    unit_layer = dict(HEADER_ONLY)
    for dirpath, _, files in os.walk(src):
        for f in files:
            unit_layer[f.split(".")[0]] = os.path.relpath(dirpath, src).split(os.sep)[0]
    def included_layer(inc):  # "dfmrac/sim/kernel.hpp" or "dfmrac/problem.hpp"
        parts = inc.split("/")
        return parts[1] if len(parts) > 2 else unit_layer.get(parts[1].split(".")[0])
    problems = []
    for base, public in ((src, False), (os.path.join(root, "include", "dfmrac"), True)):
        for dirpath, _, files in os.walk(base):
            for f in files:
                path = os.path.join(dirpath, f)
                layer = unit_layer.get(f.split(".")[0]) if public else os.path.relpath(dirpath, src).split(os.sep)[0]
                if layer not in ORDER:
                    problems.append(f"{path}: no layer (add it to a folder of src/dfmrac/)")
                    continue
                for inc in re.findall(r'#include "(dfmrac/[^"]+)"', open(path, encoding="utf-8").read()):
                    got = included_layer(inc)
                    if public and len(inc.split("/")) > 2:
                        problems.append(f"{path}: a public header includes the internal {inc}")
                    elif got not in ORDER:
                        problems.append(f"{path}: includes {inc}, which is in no layer")
                    elif ORDER.index(got) > ORDER.index(layer):
                        problems.append(f"{path} ({layer}) includes {inc} ({got}), a later layer")
    for p in problems:
        print("check_layers: " + p)
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1] if len(sys.argv) > 1 else os.path.join(os.path.dirname(__file__), "..", "..")))
