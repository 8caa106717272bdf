#!/usr/bin/env bash
# Build AMRISim (MobileSim's continuation: same Stage core, same ARIA protocol) without its
# ROS 1 interface, from the AMRISim source archive, against an AriaCoda that is already built.
#
#   scripts/build_amrisim.sh DIR ARIA_DIR [ARCHIVE]
#     -> DIR/AMRISim/AMRISim
#
# ARIA_DIR is AriaCoda's folder (with lib/libAria.so, e.g. from shared/mobilesim/build.sh).
# ARCHIVE defaults to ../shared/vendor/AMRISim-src.tar.gz beside this checkout.
# Needs the same Debian packages as MobileSim (g++ make pkg-config libgtk2.0-dev automake
# autoconf libtool xvfb). A few minutes on 2 cores. Safe to re-run: skips what is built.
#
# Run it headless (its --nogui still needs an X display):
#   Xvfb :98 -screen 0 1024x768x24 -nolisten tcp &
#   AMRISIM=DIR/AMRISim DISPLAY=:98 DIR/AMRISim/AMRISim --nogui --noninteractive \
#     --no-network-discovery --no-crash-handler -m FILE.map -r peoplebot-sh:robot -p 8101
# (each -r needs a name: an unnamed one stops on an assertion). `mjxbot mobilesim
# --simulator amrisim --mobilesim DIR/AMRISim/AMRISim` does all of this itself.
set -euo pipefail
DIR=${1:?usage: build_amrisim.sh DIR ARIA_DIR [ARCHIVE]}
ARIA_DIR=$(cd "${2:?usage: build_amrisim.sh DIR ARIA_DIR [ARCHIVE]}" && pwd)
HERE=$(cd "$(dirname "$0")/.." && pwd)
ARCHIVE=${3:-$HERE/../shared/vendor/AMRISim-src.tar.gz}
[ -f "$ARIA_DIR/lib/libAria.so" ] || { echo "build_amrisim.sh: $ARIA_DIR/lib/libAria.so: not built" >&2; exit 2; }
[ -f "$ARCHIVE" ] || { echo "build_amrisim.sh: $ARCHIVE: no such archive" >&2; exit 2; }
ARCHIVE=$(cd "$(dirname "$ARCHIVE")" && pwd)/$(basename "$ARCHIVE")
mkdir -p "$DIR" && cd "$DIR"
if [ -x AMRISim/AMRISim ]; then
  echo "AMRISim: $DIR/AMRISim/AMRISim (already built)"
  exit 0
fi
[ -d AMRISim ] || tar -xzf "$ARCHIVE"
cd AMRISim
# At this version the average-interval line of Stage's GUI divides by an undeclared 'i';
# the 'r' declared just above it is meant.
sed -i 's|( (s/i) \* 0.20 )|( (s/r) * 0.20 )|' stage/src/gui.c
FLAGS=(AMRISIM_INCLUDE_ROS1=no "ARIA=$ARIA_DIR")
# Stage's configure on its own first: under -j2 two configures run at once and collide.
make "${FLAGS[@]}" stage/config.status
# 'all' also wants a map that the archive leaves out, so build the program only.
make -j2 "${FLAGS[@]}" AMRISim
echo "AMRISim: $DIR/AMRISim/AMRISim"
