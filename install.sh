#!/usr/bin/env bash
# Set Joinery up on a fresh Debian machine with Python 3.11, then run the main job.
#   ./install.sh           install everything into .venv/ and build the thesis domain D1 in simulation
#   ./install.sh --no-run  install only
set -euo pipefail
cd "$(dirname "$0")"

run_main=1
[[ "${1:-}" == "--no-run" ]] && run_main=0

# System libraries the Python wheels need (open3d: libusb-1.0).
missing=()
ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0' || missing+=(libusb-1.0-0)
if ((${#missing[@]})); then
  if [[ $EUID -eq 0 ]]; then apt_get=(apt-get)
  elif command -v sudo >/dev/null; then apt_get=(sudo apt-get)
  else
    echo "install.sh: the Debian package(s) ${missing[*]} are needed (open3d loads libusb-1.0.so.0)." >&2
    echo "install.sh: run as root, or: sudo apt-get install ${missing[*]}" >&2
    exit 1
  fi
  "${apt_get[@]}" update -qq && "${apt_get[@]}" install -y -qq "${missing[@]}" >/dev/null
fi

python=""
for candidate in python3.11 python3; do
  if command -v "$candidate" >/dev/null && "$candidate" -c 'import sys; sys.exit(sys.version_info[:2] != (3, 11))'; then
    python=$candidate; break
  fi
done
if [[ -z $python ]]; then
  echo "install.sh: Python 3.11 is required (apt-get install python3.11 python3.11-venv)" >&2
  exit 1
fi

[[ -x .venv/bin/python ]] || "$python" -m venv .venv
.venv/bin/python -m pip install -q --upgrade pip
# torch is pinned to the CPU build (torch==2.13.0); a loose pin would pull a CUDA build.
.venv/bin/python -m pip install -q -e '.[dev]'
.venv/bin/python -m pip install -q -e plugins/joinery-example-skill
.venv/bin/python -m pip install -q -e plugins/joinery-tooltidy

if ((run_main)); then
  .venv/bin/joinery run domains/beams/data/tasks/d1.yaml
fi
