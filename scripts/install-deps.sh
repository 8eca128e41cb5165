#!/usr/bin/env bash
# Installs the Debian 12 packages echoslice builds, tests and runs with — only those not
# installed yet, so a machine that has them all is not touched. Needs root (or sudo).
set -euo pipefail

packages=(
  build-essential cmake ninja-build pkg-config
  libglm-dev libglfw3-dev libimgui-dev libegl-dev libgl-dev libepoxy-dev libegl-mesa0 libgl1-mesa-dri
  libopenimageio-dev openimageio-tools libimath-dev fonts-dejavu-core
  libusb-1.0-0-dev libboost-dev libboost-system-dev libturbojpeg0-dev
  libtomlplusplus-dev libcli11-dev libspdlog-dev libfmt-dev nlohmann-json3-dev
  zlib1g-dev libpugixml-dev libopenigtlink-dev
  libgtest-dev libgmock-dev xvfb xauth clang libclang-rt-14-dev glslang-tools
  python3 chromium chromium-driver
  # H.264 video (output.rtsp, output.hls): GStreamer's appsrc/appsink, x264enc (plugins-ugly),
  # h264parse and hlssink2 (plugins-bad), rtph264pay (plugins-good), its RTSP server; ffmpeg's
  # ffprobe and ffmpeg are the tests' clients.
  libgstreamer1.0-dev libgstreamer-plugins-base1.0-dev libgstrtspserver-1.0-dev
  gstreamer1.0-plugins-base gstreamer1.0-plugins-good gstreamer1.0-plugins-bad
  gstreamer1.0-plugins-ugly ffmpeg
)

missing=()
for package in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$package")
  fi
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} Debian packages present"
  exit 0
fi

as_root=()
if [ "$(id -u)" -ne 0 ]; then
  if command -v sudo >/dev/null; then
    as_root=(sudo)
  else
    echo "install-deps: missing packages: ${missing[*]}; run this script as root" >&2
    exit 1
  fi
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"
