#!/usr/bin/env bash
# One command from a fresh Debian 12 machine to a calibration result:
# installs the Debian packages, builds pemcal, and calibrates the bundled
# real example (configs/accgyro.yaml -> results/accgyro_result.yaml and its
# report, results/accgyro_report.html).
set -euo pipefail
cd "$(dirname "$0")/.."

packages=(cmake g++ make libeigen3-dev libceres-dev libnlopt-cxx-dev libyaml-cpp-dev
          libgtest-dev libbenchmark-dev libcli11-dev
          pybind11-dev python3-dev python3-numpy python3-pytest
          chromium python3-pil)   # the report's browser test
if [ "$(id -u)" -eq 0 ]; then sudo=""; else sudo="sudo"; fi
$sudo apt-get update
DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y --no-install-recommends "${packages[@]}"

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j "$(nproc)"
build/pemcal calibrate configs/accgyro.yaml
