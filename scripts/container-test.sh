#!/usr/bin/env bash
# Builds the container image (deploy/Containerfile) offline and proves it
# works: healthy by its own HEALTHCHECK, FK/IK through d2ctl from the host,
# an applied calibration that survives a container restart, a clean and quick
# exit on SIGTERM, the runtime image's size (target: under 200 MB); then
# deploy/compose.yaml itself under podman-compose (published port, mounted
# config, restart policy, clean stop), and the systemd unit by
# `systemd-analyze verify`.
#
# No registry is reachable here, so the Debian base image is made locally
# (debootstrap from apt's own mirror) and cached; podman runs with settings
# of this script's own (CONTAINERS_CONF, CONTAINERS_STORAGE_CONF), never
# /etc/containers. docs/deploy.md.
#
#   ./scripts/container-test.sh            needs root (debootstrap, podman)
#   ./scripts/container-test.sh --prepare  only what needs the network and not
#                                          our build: the tools, the base image,
#                                          the build stage's package layer
#                                          (scripts/test.sh runs it beside the
#                                          host's compile)
#   D2DELTA_CONTAINER_CACHE=DIR            where the base tarball and podman's
#                                          storage live (default
#                                          /var/tmp/d2delta-container)
set -euo pipefail
# Never `producer | grep -q`: grep -q exits at its first match, the
# producer then dies of SIGPIPE, and pipefail fails the check (seen once in
# a clean-clone CI run). `grep PATTERN >/dev/null` reads all its input.
source "$(dirname "$0")/common.sh"
prepare=0
case "${1:-}" in
  --prepare) prepare=1 ;;
  "") ;;
  *) echo "usage: $0 [--prepare]" >&2; exit 2 ;;
esac

CACHE=${D2DELTA_CONTAINER_CACHE:-/var/tmp/d2delta-container}
IMAGE=localhost/d2delta:test
NAME=d2delta-container-test
VOLUME=d2delta-container-test-state
start=$SECONDS
export BUILD_DIR

need=()
for p in podman buildah debootstrap uidmap runc podman-compose systemd; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep 'install ok installed' >/dev/null ||
    need+=("$p")
done
if [ ${#need[@]} -gt 0 ]; then
  step "installing ${need[*]}"
  DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
    "${need[@]}"
fi

# --- podman settings of our own --------------------------------------------
mkdir -p "$CACHE/storage" "$CACHE/run"
cat > "$CACHE/containers.conf" <<EOF
[containers]
default_ulimits = ["nofile=20000:20000", "nproc=32768:32768"]
[engine]
runtime = "runc"
cgroup_manager = "cgroupfs"
events_logger = "file"
EOF
cat > "$CACHE/storage.conf" <<EOF
[storage]
driver = "overlay"
graphroot = "$CACHE/storage"
runroot = "$CACHE/run"
EOF
export CONTAINERS_CONF="$CACHE/containers.conf"
export CONTAINERS_STORAGE_CONF="$CACHE/storage.conf"
# The storage driver named from the first command on a fresh root (without
# it every `podman run` here waits 20 s).
# (Without systemd podman reports, harmlessly, that it cannot add health
# timers: those lines are dropped.)
pm() {
  podman --storage-driver overlay "$@" 2> >(grep -v "systemd connection" >&2)
}

COMPOSE_PROJECT=d2delta-compose-test
COMPOSE_LOG="$CACHE/compose.log"
compose() {
  podman-compose -p "$COMPOSE_PROJECT" -f "$ROOT/deploy/compose.yaml" \
    -f "$CACHE/compose.test.yaml" "$@" >>"$COMPOSE_LOG" 2>&1
}
cleanup() {
  pm rm -f -t 0 "$NAME" >/dev/null 2>&1 || true
  pm volume rm -f "$VOLUME" >/dev/null 2>&1 || true
  if [ -f "$CACHE/compose.test.yaml" ]; then
    compose down -v || true
    pm network rm -f "${COMPOSE_PROJECT}_default" >/dev/null 2>&1 || true
  fi
}
trap cleanup EXIT
cleanup

# --- the base image, made locally and cached ---------------------------------
# The mirror apt itself uses (deb822 .sources or a classic sources.list).
mirror() {
  local uri=""
  if compgen -G "/etc/apt/sources.list.d/*.sources" >/dev/null; then
    uri=$(awk '/^URIs:/ {print $2; exit}' /etc/apt/sources.list.d/*.sources)
  fi
  if [ -z "$uri" ] && [ -f /etc/apt/sources.list ]; then
    uri=$(awk '$1 == "deb" && $0 !~ /security/ {
      for (i = 2; i <= NF; i++) if ($i ~ /^[a-z]+:\/\//) {print $i; exit}
    }' /etc/apt/sources.list)
  fi
  [ -n "$uri" ] || { echo "no apt mirror found in /etc/apt" >&2; return 1; }
  echo "$uri"
}
BASE_TAR="$CACHE/bookworm-minbase.tar"
if ! pm image exists localhost/bookworm-base; then
  if [ ! -s "$BASE_TAR" ]; then
    step "base image: debootstrap bookworm from $(mirror)"
    rootfs=$(mktemp -d "$CACHE/rootfs.XXXX")
    debootstrap --variant=minbase bookworm "$rootfs" "$(mirror)" >/dev/null
    # Trim what an image never needs: apt's caches and lists, docs, man
    # pages, locales.
    rm -rf "$rootfs"/var/cache/apt/archives/*.deb "$rootfs"/var/cache/apt/*.bin \
      "$rootfs"/var/lib/apt/lists/* "$rootfs"/usr/share/doc/* \
      "$rootfs"/usr/share/man/* "$rootfs"/usr/share/info/* \
      "$rootfs"/usr/share/locale/* "$rootfs"/var/log/*.log
    tar -C "$rootfs" -c . > "$BASE_TAR.tmp" && mv "$BASE_TAR.tmp" "$BASE_TAR"
    rm -rf "$rootfs"
  fi
  step "base image: import"
  pm import "$BASE_TAR" localhost/bookworm-base >/dev/null
fi
pm tag localhost/bookworm-base docker.io/library/debian:bookworm
pm tag localhost/bookworm-base docker.io/library/debian:bookworm-slim

if [ "$prepare" -eq 1 ]; then
  step "image build: the build stage's package layer (deploy/Containerfile)"
  pm build --pull=never --format docker --layers --target build-deps \
    -f "$ROOT/deploy/Containerfile" -t localhost/d2delta-build-deps:test "$ROOT"
  trap - EXIT
  step "container prepared in $((SECONDS - start)) s"
  exit 0
fi

# --- build ---------------------------------------------------------------------
step "image build (deploy/Containerfile; the apt layer is cached)"
build_start=$SECONDS
# The HMI bundle the host built (the build stage has no npm of ours).
"$ROOT/scripts/stage-web.sh"
# The host build's compiler cache (scripts/common.sh): the build stage's
# compile reuses its objects. The mount is not part of any layer.
mkdir -p "$CCACHE_DIR"
pm build --pull=never --format docker --layers -v "$CCACHE_DIR:/ccache" \
  --build-arg D2DELTA_GIT_COMMIT="$(git -C "$ROOT" rev-parse --short HEAD 2>/dev/null || echo unknown)" \
  -f "$ROOT/deploy/Containerfile" -t "$IMAGE" "$ROOT"
echo "image built in $((SECONDS - build_start)) s"
size_bytes=$(pm image inspect --format '{{.Size}}' "$IMAGE")
size_mb=$((size_bytes / 1000000))
echo "runtime image: $size_mb MB (target < 200 MB)"
[ "$size_mb" -lt 200 ] || { echo "image too large" >&2; exit 1; }
[ "$(pm image inspect --format '{{.Config.User}}' "$IMAGE")" = d2delta ] ||
  { echo "the image does not run as user d2delta" >&2; exit 1; }
pm image inspect --format '{{json .Config.Healthcheck}}' "$IMAGE" | grep d2ctl >/dev/null ||
  { echo "the image has no HEALTHCHECK (built without --format docker?)" >&2; exit 1; }
[ "$(pm image inspect --format '{{index .Config.Labels "org.opencontainers.image.licenses"}}' "$IMAGE")" = Apache-2.0 ] ||
  { echo "the image does not say its licence (Apache-2.0)" >&2; exit 1; }

# --- TLS and tokens, made for this test (docs/security.md) ----------------------
# A CA, a server certificate for localhost and 127.0.0.1, and one admin token
# (applying a calibration needs admin). The host's clients take them from the
# environment, like every d2delta client.
SECRETS="$CACHE/secrets"
rm -rf "$SECRETS"
mkdir -p "$SECRETS/tls"
(
  cd "$SECRETS/tls"
  ec=(-newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes)
  openssl req -x509 "${ec[@]}" -keyout ca.key -out ca.pem -days 2 \
    -subj /CN=d2delta-container-test-ca 2>/dev/null
  openssl req "${ec[@]}" -keyout server.key -out server.csr -subj /CN=localhost \
    2>/dev/null
  printf 'subjectAltName=DNS:localhost,IP:127.0.0.1\n' > server.ext
  openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial \
    -days 2 -out server.pem -extfile server.ext 2>/dev/null
  rm -f ca.key server.csr server.ext ca.srl
  # The image's user (d2delta) must read the key through the bind mount.
  chmod 644 server.key
)
TOKEN=$(openssl rand -hex 32)
printf 'tokens:\n  - name: container-test\n    role: admin\n    sha256: %s\n' \
  "$(printf %s "$TOKEN" | sha256sum | cut -d' ' -f1)" > "$SECRETS/tokens.yaml"
export D2DELTA_TLS_CA="$SECRETS/tls/ca.pem" D2DELTA_TOKEN="$TOKEN"
SECRET_MOUNTS=(-v "$SECRETS/tls:/etc/d2delta/tls:ro"
               -v "$SECRETS/tokens.yaml:/etc/d2delta/tokens.yaml:ro")

# --- run ----------------------------------------------------------------------
PORT=$("$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
TARGET=127.0.0.1:$PORT
D2CTL="$BUILD_DIR/bin/d2ctl"
pm volume create "$VOLUME" >/dev/null
MPORT=$("$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
HPORT=$("$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
# The image's config (0.0.0.0:50051 and 0.0.0.0:9464) on the host's network
# would take the host's ports: listen on free loopback ports instead.
# CAP_SYS_NICE and an rtprio limit give the loop SCHED_FIFO.
RTPRIO=99
run_container() {
  local common=(-d --name "$NAME" --network host "${SECRET_MOUNTS[@]}"
                -v "$VOLUME:/var/lib/d2delta" -e D2DELTA_HEALTH_TARGET="$TARGET")
  local args=(--config /etc/d2delta/d2deltad.yaml --listen "$TARGET"
              --metrics "127.0.0.1:$MPORT" --http-listen "127.0.0.1:$HPORT")
  pm run "${common[@]}" --cap-add SYS_NICE --ulimit rtprio=99:99 \
    "$IMAGE" "${args[@]}" >/dev/null 2>&1 ||
  { pm rm -f "$NAME" >/dev/null 2>&1 || true
    RTPRIO=0
    echo "(no rtprio ulimit here: without real-time priority)"
    pm run "${common[@]}" --cap-add SYS_NICE "$IMAGE" "${args[@]}" >/dev/null; }
}
wait_healthy() {
  local name=${1:-$NAME} deadline=$((SECONDS + 30))
  until pm healthcheck run "$name" >/dev/null 2>&1; do
    if [ $SECONDS -gt $deadline ]; then
      pm logs "$name" >&2 || true
      echo "the container did not become healthy" >&2
      return 1
    fi
    sleep 0.5
  done
  echo "healthy: $(pm inspect --format '{{.State.Health.Status}}' "$name" 2>/dev/null || echo yes)"
}

step "run, health"
run_container
wait_healthy
"$D2CTL" --target "$TARGET" info | sed -n '1p;$p'
"$D2CTL" --target "$TARGET" info | grep "^control loop: SCHED_FIFO" >/dev/null ||
  echo "note: the control loop did not get real-time priority here"

step "TLS and tokens: refused without them, metrics served"
# (10 s: a TLS handshake on a loaded machine must not turn the refusal into
# a deadline.)
env -u D2DELTA_TLS_CA "$D2CTL" --target "$TARGET" --timeout 10 info >/dev/null 2>&1 &&
  { echo "a plaintext client was served by the TLS container" >&2; exit 1; }
out=$(env -u D2DELTA_TOKEN "$D2CTL" --target "$TARGET" --timeout 10 info 2>&1) &&
  { echo "a client without a token was served" >&2; exit 1; }
echo "$out" | grep UNAUTHENTICATED >/dev/null ||
  { echo "no token: expected UNAUTHENTICATED, got: $out" >&2; exit 1; }
echo "plaintext: refused; no token: UNAUTHENTICATED"
"$PYTHON" -c "import urllib.request; t = urllib.request.urlopen('http://127.0.0.1:$MPORT/metrics', timeout=5).read().decode(); assert 'd2delta_build_info' in t; print('metrics:', len(t.splitlines()), 'lines')"

step "FK and IK through d2ctl from the host"
# The image's server is the release of this tree (VERSION, docs/releasing.md).
image_version="$("$D2CTL" --target "$TARGET" --json info |
  "$PYTHON" -c 'import json, sys; print(json.load(sys.stdin)["build"]["version"])')"
[ "$image_version" = "$(cat "$ROOT/VERSION")" ] ||
  { echo "the image's d2deltad is version $image_version, VERSION says $(cat "$ROOT/VERSION")" >&2; exit 1; }
"$D2CTL" --target "$TARGET" fk 0.2 -0.1
"$D2CTL" --target "$TARGET" ik 10 -150

step "the HMI and HTTP/JSON over HTTPS (the same certificate and tokens)"
HPORT=$HPORT "$PYTHON" - <<'EOF'
import json, os, ssl, urllib.error, urllib.request
ctx = ssl.create_default_context(cafile=os.environ["D2DELTA_TLS_CA"])
base = f"https://localhost:{os.environ['HPORT']}/"
page = urllib.request.urlopen(base, timeout=10, context=ctx).read().decode()
assert "<script" in page and "app.js" in page, page[:300]
def fk(token):
    req = urllib.request.Request(
        base + "d2delta.v1.KinematicsService/ForwardKinematics",
        data=json.dumps({"joints": {"theta1_rad": 0.2, "theta4_rad": -0.1}}).encode(),
        headers={"Content-Type": "application/json",
                 **({"Authorization": f"Bearer {token}"} if token else {})})
    return json.loads(urllib.request.urlopen(req, timeout=10, context=ctx).read())
tool = fk(os.environ["D2DELTA_TOKEN"])["configuration"]["tool"]
# paper-notes' reference: FK(0.2, -0.1) = (-4.801082059, -124.382498598) mm
assert abs(tool["x_mm"] + 4.801082059) < 1e-6 and abs(tool["y_mm"] + 124.382498598) < 1e-6, tool
try:
    fk(None)
    raise SystemExit("HTTP without a token was served")
except urllib.error.HTTPError as e:
    assert e.code == 401, e.code
print(f"HMI page served ({len(page)} bytes); FK over HTTPS {tool}; no token: 401")
EOF

step "a calibration applied, then the container restarted"
D2DELTA_TARGET=$TARGET "$PYTHON" - <<'EOF'
import os, sys
sys.path.insert(0, os.path.join(os.environ["BUILD_DIR"], "python"))
import d2delta
with d2delta.connect(os.environ["D2DELTA_TARGET"]) as robot:
    nominal = robot.info().geometry.l2_mm
    with robot.lease("container-test"):
        robot.apply_calibration({"l2_mm": nominal + 0.5}, source="container test")
    info = robot.info()
    assert abs(info.geometry.l2_mm - (nominal + 0.5)) < 1e-9, info.geometry
    print(f"applied: l2_mm {nominal} -> {info.geometry.l2_mm} ({info.geometry_source})")
EOF
pm stop -t 10 "$NAME" >/dev/null
pm rm "$NAME" >/dev/null
run_container
wait_healthy
D2DELTA_TARGET=$TARGET "$PYTHON" - <<'EOF'
import os, sys
sys.path.insert(0, os.path.join(os.environ["BUILD_DIR"], "python"))
import d2delta
with d2delta.connect(os.environ["D2DELTA_TARGET"]) as robot:
    info = robot.info()
    assert abs(info.geometry.l2_mm - (info.nominal_geometry.l2_mm + 0.5)) < 1e-9, info
    print(f"after the restart: l2_mm {info.geometry.l2_mm} ({info.geometry_source})")
EOF

step "SIGTERM: a clean and quick exit"
t0=$(date +%s.%N)
pm kill --signal TERM "$NAME" >/dev/null
code=$(pm wait "$NAME")
t1=$(date +%s.%N)
took=$("$PYTHON" -c "print(f'{$t1 - $t0:.2f}')")
[ "$code" = 0 ] || { pm logs "$NAME" | tail -20 >&2; exit 1; }
# The 3 s budget by the server's own log, from the signal to its last line
# (log lines start with a UTC timestamp): the time podman takes to report
# the exit on a loaded machine does not count, and is only printed.
pm logs "$NAME" 2>&1 | "$PYTHON" -c '
import datetime, re, sys
def at(line):
    return datetime.datetime.fromisoformat(line.split()[0].rstrip("Z")).timestamp()
lines = sys.stdin.read().splitlines()
signal = next(l for l in lines if re.search(r"stop signal=15", l))
stopped = next(l for l in lines if re.search(r"\bstopped$", l))
took = at(stopped) - at(signal)
print(f"server: signal to exit {took:.2f} s (limit 3 s)")
sys.exit(0 if 0 <= took < 3.0 else 1)' ||
  { echo "the exit took longer than 3 s" >&2; exit 1; }
echo "exit code $code; podman saw it after ${took} s"
pm logs "$NAME" 2>&1 | tail -2

step "deploy/compose.yaml under podman-compose"
# The shipped file as it is, plus an override of this test's: the image just
# built, and the ulimits this machine grants (a --ulimit replaces podman's
# defaults, and the nofile default is refused here; rtprio only if granted).
cat > "$CACHE/compose.test.yaml" <<EOF
services:
  d2deltad:
    image: $IMAGE
    ulimits:
      rtprio: $RTPRIO
      nofile: 20000
      nproc: 32768
EOF
: > "$COMPOSE_LOG"
CPORT=$("$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
CNAME=${COMPOSE_PROJECT}_d2deltad_1
CMPORT=$("$PYTHON" -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
# The compose file's variables (exported: the cleanup's `down` reads them
# too).
export D2DELTA_PORT=$CPORT D2DELTA_METRICS_PORT=$CMPORT \
  D2DELTA_TLS_DIR="$SECRETS/tls" D2DELTA_TOKENS_FILE="$SECRETS/tokens.yaml"
compose up -d --no-build ||
  { cat "$COMPOSE_LOG" >&2; echo "podman-compose up failed" >&2; exit 1; }
wait_healthy "$CNAME"
# Through the published ports on the compose network, with the mounted
# container config (TLS and tokens), certificates and tokens.
"$D2CTL" --target "127.0.0.1:$CPORT" info | sed -n '1p'
"$D2CTL" --target "127.0.0.1:$CPORT" fk 0.2 -0.1 >/dev/null
"$PYTHON" -c "import urllib.request; assert 'd2delta_build_info' in urllib.request.urlopen('http://127.0.0.1:$CMPORT/metrics', timeout=5).read().decode()"
echo "TLS, token and metrics through the published ports"
pm inspect --format '{{range .Mounts}}{{.Destination}} rw={{.RW}}{{"\n"}}{{end}}' "$CNAME" |
  grep -x "/etc/d2delta/d2deltad.yaml rw=false" >/dev/null ||
  { echo "the config is not mounted read-only" >&2; exit 1; }
# restart: unless-stopped brings a crashed server back.
kill -KILL "$(pm inspect --format '{{.State.Pid}}' "$CNAME")"
deadline=$((SECONDS + 30))
until [ "$(pm inspect --format '{{.RestartCount}}' "$CNAME")" -ge 1 ] &&
  "$D2CTL" --target "127.0.0.1:$CPORT" --timeout 1 health >/dev/null 2>&1; do
  [ $SECONDS -lt $deadline ] ||
    { echo "the restart policy did not bring the server back" >&2; exit 1; }
  sleep 0.5
done
echo "killed the server: restarted by the policy (restarts: $(pm inspect --format '{{.RestartCount}}' "$CNAME"))"
compose stop
code=$(pm inspect --format '{{.State.ExitCode}}' "$CNAME")
echo "podman-compose stop: exit code $code"
[ "$code" = 0 ] || { pm logs "$CNAME" | tail -20 >&2; exit 1; }
compose down -v
pm network rm -f "${COMPOSE_PROJECT}_default" >/dev/null 2>&1 || true

step "deploy/systemd/d2deltad.service: systemd-analyze verify"
# verify checks that ExecStart exists: the unit as installed, pointed at the
# build's binary. It reports unknown keys and bad values as warnings with a
# zero exit, so any output fails the test.
unit_dir=$(mktemp -d)
sed "s|/usr/local/bin/d2deltad|$BUILD_DIR/bin/d2deltad|" \
  "$ROOT/deploy/systemd/d2deltad.service" > "$unit_dir/d2deltad.service"
verify_out=$(systemd-analyze verify "$unit_dir/d2deltad.service" 2>&1) || true
rm -rf "$unit_dir"
[ -z "$verify_out" ] || { echo "$verify_out" >&2; exit 1; }
echo "systemd-analyze verify: clean"

step "container test passed in $((SECONDS - start)) s (image $size_mb MB)"
