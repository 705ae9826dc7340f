#!/usr/bin/env bash
# Set up arlayout on a fresh Debian machine: Mesa's EGL for offscreen rendering
# (installed only when missing), then a virtual environment in .venv with the
# package. With --test it also installs the test extra and Debian's Chromium
# (the contact-sheet test opens index.html in it). Safe to run again: it does
# only what is missing.
set -euo pipefail
cd "$(dirname "$0")/.."

want=(libegl1 libegl-mesa0 libgl1-mesa-dri libgl1 libopengl0)
extra="."
if [ "${1:-}" = "--test" ]; then
    want+=(chromium)
    extra=".[test]"
fi
need=()
for pkg in "${want[@]}"; do
    dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed" || need+=("$pkg")
done
if [ ${#need[@]} -gt 0 ]; then
    echo "installing system packages: ${need[*]}"
    SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
    $SUDO apt-get update -qq
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq "${need[@]}" >/dev/null
fi

PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
.venv/bin/python -m pip install -q --upgrade pip
.venv/bin/python -m pip install -q -e "$extra"

# the pretrained scene-parsing network is not part of arlayout: it is installed into the user's model folder
# ($ARLAYOUT_MODELS or ~/.local/share/arlayout/models), translated from ../shared when this checkout has it, else
# downloaded from its upstream location; without it the built-in floor model serves. A network already installed
# from the same file (same sha256) is left as it is.
net=ade20k-mosaic-r3
if ! { [ -d "../shared/models/$net" ] && .venv/bin/arlayout models install "$net" --from "../shared/models/$net"; } \
        && ! .venv/bin/arlayout models install "$net"; then
    echo "note: $net could not be installed; the built-in floor model will serve (install it later with" \
         "'arlayout models install $net --from FILE')"
fi

# numba compiles the layout solver and the renderer's kernels on their first use and caches them beside
# the sources: run the shipped example once now (into a scratch folder), so that the first photo of the
# user's runs as fast as the rest
if ! .venv/bin/python -c "import sys; from pipeline.layout import solver_compiled; sys.exit(0 if solver_compiled() else 1)"; then
    echo "compiling arlayout's numba code on the shipped example (once per install: about two minutes)"
    scratch=$(mktemp -d)
    trap 'rm -rf "$scratch"' EXIT
    .venv/bin/arlayout examples/room.jpg --furniture examples/living-room.yaml --out "$scratch/room" -q
fi
