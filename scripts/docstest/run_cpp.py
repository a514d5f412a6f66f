"""Runs a page's cpp blocks, each a whole program, as a user builds one:
the build is installed into a temporary prefix (cmake --install), a CMake
project with find_package(d2delta) builds every block of the page, and each
program runs in the page's working directory against the docs' server."""

import os
import shutil
import tempfile

from . import process
from .report import Failure

TIMEOUT_S = 300
_PROJECT = """cmake_minimum_required(VERSION 3.22)
project(d2delta_docs_page LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(d2delta 1.0 REQUIRED)
"""
# As docs/getting-started-cpp.md's project links it.
_TARGET = """add_executable(block{i} block{i}.cc)
target_link_libraries(block{i} PRIVATE d2delta::client)
"""


def _run(cmd, cwd, env):
    return process.run(cmd, cwd, env, TIMEOUT_S)


def run_page(blocks, build_dir, env, cwd):
    """Yields one Failure or None per block."""
    with tempfile.TemporaryDirectory(prefix="d2delta-docs-cpp-") as tmp:
        prefix = os.path.join(tmp, "prefix")
        status, out = _run(["cmake", "--install", build_dir, "--prefix",
                            prefix], tmp, env)
        if status != 0:
            yield Failure(blocks[0], "cmake --install of the build failed",
                          out)
            return
        source = os.path.join(tmp, "src")
        os.makedirs(source)
        project = _PROJECT
        for i, block in enumerate(blocks):
            with open(os.path.join(source, f"block{i}.cc"), "w") as f:
                f.write(f"#line {block.line + 1} \"{block.path}\"\n")
                f.write(block.text)
            project += _TARGET.format(i=i)
        with open(os.path.join(source, "CMakeLists.txt"), "w") as f:
            f.write(project)
        binary = os.path.join(tmp, "build")
        configure = ["cmake", "-S", source, "-B", binary,
                     f"-DCMAKE_PREFIX_PATH={prefix}"]
        if shutil.which("ccache"):
            configure.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        status, out = _run(configure, tmp, env)
        if status != 0:
            yield Failure(blocks[0], "find_package(d2delta) against the "
                          "installed build failed", out)
            return
        for i, block in enumerate(blocks):
            status, out = _run(["cmake", "--build", binary, "--target",
                                f"block{i}", "-j2"], tmp, env)
            if status != 0:
                yield Failure(block, "does not compile against the installed "
                              "package", out)
                continue
            status, out = _run([os.path.join(binary, f"block{i}")], cwd, env)
            if status != block.exit_status:
                yield Failure(block, f"exit status {status}, expected "
                              f"{block.exit_status}", out)
                continue
            yield Failure.from_output_check(block, out)
