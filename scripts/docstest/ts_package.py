"""Where the ts blocks find @d2delta/client.

Preferred: the package as users install it, the tarball the build packs
(BUILD/ts/d2delta-client-*.tgz), extracted into the page's node_modules.
Until the build packs one: the package's sources (client/ts/src, with the
code the build generates in BUILD/ts/gen), by tsconfig paths. Either way the
other packages come from the repository's node_modules (package-lock.json),
so nothing is fetched."""

import glob
import os
import tarfile


def tarball(build_dir):
    found = sorted(glob.glob(os.path.join(build_dir, "ts",
                                          "d2delta-client-*.tgz")),
                   key=os.path.getmtime)
    return found[-1] if found else None


def missing(root, build_dir):
    """Why the ts blocks cannot run here, or None."""
    needs = [(os.path.join(root, "node_modules", ".bin", tool), "npm ci")
             for tool in ("tsc", "esbuild")]
    if not tarball(build_dir):
        needs += [(os.path.join(root, "client", "ts", "src", "index.ts"),
                   "the TypeScript client package"),
                  (os.path.join(build_dir, "ts", "gen", "d2delta"),
                   "its generated code (the build's d2delta_web target)")]
    gone = [f"{path} ({what})" for path, what in needs
            if not os.path.exists(path)]
    return "; ".join(gone) or None


def _mirror(source, target):
    """target/NAME -> source/NAME for each package; scopes (@x) one level
    deeper, so that a package can be added to a scope of the repository's."""
    os.makedirs(target, exist_ok=True)
    for name in os.listdir(source):
        if name.startswith("@"):
            _mirror(os.path.join(source, name), os.path.join(target, name))
        else:
            os.symlink(os.path.join(source, name), os.path.join(target, name))


def install(root, build_dir, into):
    """Makes into/node_modules; returns the tsconfig paths the page needs
    (none when the tarball is installed)."""
    modules = os.path.join(into, "node_modules")
    _mirror(os.path.join(root, "node_modules"), modules)
    packed = tarball(build_dir)
    if packed:
        client = os.path.join(modules, "@d2delta", "client")
        if os.path.islink(client):
            os.unlink(client)
        with tarfile.open(packed) as tar:
            tar.extractall(os.path.join(into, "unpacked"))
        os.makedirs(os.path.dirname(client), exist_ok=True)
        os.rename(os.path.join(into, "unpacked", "package"), client)
        return {}
    src = os.path.join(root, "client", "ts", "src")
    return {"@d2delta/client": [os.path.join(src, "index.ts")],
            "@d2delta/client/*": [os.path.join(src, "*.ts")],
            "@d2delta/gen/*": [os.path.join(build_dir, "ts", "gen", "*")]}
