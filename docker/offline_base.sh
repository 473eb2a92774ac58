#!/usr/bin/env bash
# For a host that can reach Debian's mirror and PyPI but neither Docker Hub nor PyTorch's index (a closed network, a
# proxy): build a stand-in for python:3.11-slim from Debian bookworm (Python 3.11) and a package index of the CPU
# torch, then print the build command that uses both.
#
#   sudo bash docker/offline_base.sh [WORK_DIR]      # default WORK_DIR: /tmp/wagdat-docker
#
# Needs root (debootstrap, chroot), debootstrap, an engine (podman or docker) and pip; the CPU wheel of torch 2.13.0
# must be reachable by this host's pip (PyPI's own torch is the CUDA build). The host's extra CA certificates
# (/usr/local/share/ca-certificates, a proxy's for instance) go into the image, so that pip inside it trusts what
# this host trusts. The index is served on 127.0.0.1:8765 for the build (hence --network host); stop it afterwards
# with the command printed at the end.
set -euo pipefail

WORK=${1:-/tmp/wagdat-docker}
ENGINE=${ENGINE:-$(command -v podman || command -v docker)}
BASE=localhost/python-bookworm:3.11
PORT=8765
mkdir -p "$WORK"

if ! "$ENGINE" image exists "$BASE" 2>/dev/null && ! "$ENGINE" image inspect "$BASE" >/dev/null 2>&1; then
  rm -rf "$WORK/rootfs"
  debootstrap --variant=minbase --include=python3,python3-venv,python3-pip,ca-certificates bookworm \
    "$WORK/rootfs" http://deb.debian.org/debian
  # As in python:3.11-slim: `python` and a pip that installs into the system (no PEP 668 marker).
  rm -f "$WORK/rootfs/usr/lib/python3.11/EXTERNALLY-MANAGED"
  ln -sf /usr/bin/python3 "$WORK/rootfs/usr/local/bin/python"
  cp /usr/local/share/ca-certificates/*.crt "$WORK/rootfs/usr/local/share/ca-certificates/" 2>/dev/null || true
  chroot "$WORK/rootfs" update-ca-certificates >/dev/null
  rm -rf "$WORK"/rootfs/var/cache/apt/archives/*.deb "$WORK"/rootfs/var/lib/apt/lists/*
  tar -C "$WORK/rootfs" -c . | "$ENGINE" import --change 'CMD ["python3"]' --change 'ENV LANG=C.UTF-8' - "$BASE"
  rm -rf "$WORK/rootfs"
fi

# A PEP 503 index of torch 2.13.0 (CPU) and its dependencies.
mkdir -p "$WORK/wheels"
pip download -q torch==2.13.0 -d "$WORK/wheels"
python3 - "$WORK" <<'EOF'
import collections, html, pathlib, re, sys, urllib.parse
work = pathlib.Path(sys.argv[1])
projects = collections.defaultdict(list)
for wheel in (work / "wheels").glob("*.whl"):
    projects[re.sub(r"[-_.]+", "-", wheel.name.split("-")[0]).lower()].append(wheel.name)
if not any(name.startswith("torch-2.13.0+cpu") for name in projects["torch"]):
    sys.exit(f"error: pip downloaded {projects['torch']}, not the CPU build of torch 2.13.0")
for project, files in projects.items():
    folder = work / "simple" / project
    folder.mkdir(parents=True, exist_ok=True)
    links = "".join(f'<a href="../../wheels/{urllib.parse.quote(f)}">{html.escape(f)}</a>\n' for f in files)
    (folder / "index.html").write_text(f"<html><body>\n{links}</body></html>\n")
EOF

python3 -m http.server "$PORT" --bind 127.0.0.1 --directory "$WORK" >"$WORK/index.log" 2>&1 &
echo "$!" >"$WORK/index.pid"
# podman: the Docker image format keeps the HEALTHCHECK (OCI has none), and the ignore file is named explicitly
# (Docker's BuildKit finds docker/Dockerfile.dockerignore by itself).
extra=""
case "$ENGINE" in *podman) extra="--format docker --ignorefile docker/Dockerfile.dockerignore " ;; esac
cat <<EOF
Base image $BASE and the torch index at http://127.0.0.1:$PORT/simple/ are ready. From the repository root:

  $ENGINE build ${extra}--network host -f docker/Dockerfile -t wagdat \\
      --build-arg BASE_IMAGE=$BASE --build-arg TORCH_INDEX_URL=http://127.0.0.1:$PORT/simple/ .

Then stop the index: kill \$(cat $WORK/index.pid)
EOF
