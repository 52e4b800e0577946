#!/usr/bin/env bash
# Installs every Debian package extract_qd needs (build, run, tests, benchmarks). Idempotent:
# apt runs only when something is missing.
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  catkin python3-catkin-pkg python3-empy python3-nose
  ros-core-dev ros-message-generation ros-message-runtime ros-std-msgs
  ros-std-srvs libstd-srvs-dev python3-std-srvs  # the optimizer's pause service (std_srvs/SetBool)
  python3-rospy python3-rostest python3-rosbag python3-roslaunch python3-rosservice python3-rostopic
  python3-rosnode python3-rosmsg rosbash
  libeigen3-dev libyaml-cpp-dev libgtest-dev googletest libbenchmark-dev
  libmujoco-dev libqhull-dev libmujoco-samples libbullet-dev liburdfdom-dev liburdfdom-tools
  ros-sensor-msgs libsensor-msgs-dev python3-sensor-msgs
  python3-yaml python3-numpy python3-scipy python3-matplotlib python3-pandas python3-tabulate  # scripts/analyse.py
  libtorch-dev libopenblas0-openmp  # the pga variation's TD3 learner (libextract_qd_pg.so); OpenBLAS is 10x the reference BLAS
  slurm-wlm munge  # campaign.py --backend slurm and its test (a real single-node Slurm)
  libssl-dev  # libcrypto: SHA-256 checkpoint checksums, HMAC-SHA256 signed traffic
  libclass-loader-dev  # task plugins loaded by name (ROS 2's class_loader; needs /usr/bin first on PATH)
  python3-setuptools  # catkin_python_setup: the Python client `extract_qd`
)
# Optional: the live view (rviz with config/rviz/extract_qd.rviz, scripts/live_view.py in a Tk
# window) and its headless screenshot (Xvfb, ImageMagick). EQD_LIVE_VIEW=1 installs them too.
if [ "${EQD_LIVE_VIEW:-0}" = "1" ]; then
  packages+=(rviz python3-tk xvfb imagemagick)
fi
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#packages[@]} packages present"
  exit 0
fi
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
echo "install_deps: installing ${missing[*]}"
$SUDO apt-get update -qq
DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
echo "install_deps: done"
