"""The working directory a page's blocks run in: the repository root as the
pages assume it (scripts/, deploy/, client/, build/bin/...), but a fresh
directory, so that the files a block writes (workspace.svg, plan.csv)
never land in the checkout. Each top-level entry is a symlink to the
checkout's; build/ links to the build directory under test."""

import os
import tempfile


def make(root, build_dir):
    work = tempfile.TemporaryDirectory(prefix="d2delta-docs-work-")
    for name in os.listdir(root):
        if name in ("build", ".git"):
            continue
        os.symlink(os.path.join(root, name), os.path.join(work.name, name))
    os.symlink(build_dir, os.path.join(work.name, "build"))
    return work
