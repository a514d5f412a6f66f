#!/usr/bin/env python3
"""Checks the include rules of docs/dev/design.md ("Layers"): each folder
includes only the layers below it. Prints every breach as FILE:LINE: RULE
and exits 1 if there is one."""
import os
import re
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

# What an include is, by its path.
KINDS = [
    (r"^grpcpp/|^grpc/|\.grpc\.pb\.h$", "grpc"),
    (r"^d2delta/(v1|config/v1)/.*\.pb\.h$|^google/protobuf/|^google/rpc/",
     "proto"),
    (r"^yaml-cpp/", "yaml"),
    (r"^d2delta/util/", "util"),
    # The simulated robot's class lives in core (core's own tests use it),
    # but to the layers above it is a concrete backend like the others.
    (r"^d2delta/core/sim_backend\.h$", "sim backend"),
    (r"^d2delta/core/", "core"),
    (r"^d2delta/(sim|modbus)/", "backend"),
    (r"^d2delta/backends/", "builtin"),
    (r"^d2delta/calibration/", "calibration"),
    (r"^d2delta/config_yaml/", "config_yaml"),
    (r"^d2delta/runtime/", "runtime"),
    (r"^d2delta/server/", "server"),
    (r"^d2delta/client/", "client"),
]

# Folder -> the kinds it must not include.
FORBIDDEN = {
    "util": {"grpc", "proto", "yaml", "core", "backend", "sim backend",
             "builtin", "calibration", "config_yaml", "runtime", "server", "client"},
    "core/include": {"grpc", "proto", "yaml", "backend", "builtin",
                     "calibration", "config_yaml", "runtime", "server",
                     "client"},
    "core/src": {"grpc", "proto", "yaml", "backend", "builtin",
                 "calibration", "config_yaml", "runtime", "server",
                 "client"},
    "core/backends/sim": {"grpc", "builtin", "calibration", "runtime",
                          "server", "client"},
    "core/backends/modbus": {"grpc", "builtin", "calibration", "runtime",
                             "server", "client"},
    "calibration": {"grpc", "backend", "sim backend", "builtin", "runtime",
                    "server", "client"},
    "proto/yaml": {"grpc", "core", "backend", "sim backend", "builtin",
                   "calibration", "runtime", "server", "client"},
    "runtime": {"grpc", "backend", "sim backend", "server", "client"},
    "server": {"backend", "sim backend", "client"},
    "client": {"core", "backend", "sim backend", "builtin", "config_yaml",
               "runtime", "server"},
    # d2fuzz drives a server through its API and hooks only.
    "tests/fuzz": {"backend", "sim backend", "builtin", "calibration",
                   "client"},
    "tests/runtime": {"grpc", "server", "client"},
}
# d2delta::calibration's Ceres code is not the client's: only the result's
# reader (calibration_result, protobuf only) may be included there.
CLIENT_CALIBRATION_OK = {"d2delta/calibration/result_json.h"}

INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^>"]+)[>"]')


def kind(path):
    for pattern, name in KINDS:
        if re.search(pattern, path):
            return name
    return None


def main():
    breaches = []
    for folder, forbidden in FORBIDDEN.items():
        top = os.path.join(ROOT, folder)
        for dirpath, _, files in os.walk(top):
            for name in files:
                if not name.endswith((".h", ".cc")):
                    continue
                path = os.path.join(dirpath, name)
                rel = os.path.relpath(path, ROOT)
                with open(path, encoding="utf-8") as f:
                    for number, line in enumerate(f, 1):
                        if (folder in ("server", "runtime") and
                                re.search(r"dynamic_cast<[^>]*Backend", line)):
                            breaches.append(f"{rel}:{number}: a cast to a "
                                            "backend type")
                        m = INCLUDE.match(line)
                        if not m:
                            continue
                        k = kind(m.group(1))
                        if folder == "client" and k == "calibration":
                            if m.group(1) in CLIENT_CALIBRATION_OK:
                                continue
                            k = "calibration (Ceres)"
                            breaches.append(f"{rel}:{number}: {folder}/ "
                                            f"includes {m.group(1)} ({k})")
                            continue
                        if k in forbidden:
                            breaches.append(f"{rel}:{number}: {folder}/ must "
                                            f"not include {m.group(1)} ({k})")
    for b in breaches:
        print(b)
    print(f"layers: {len(breaches)} breach(es) of docs/dev/design.md's include "
          "rules" if breaches else "layers: include rules kept")
    return 1 if breaches else 0


if __name__ == "__main__":
    sys.exit(main())
