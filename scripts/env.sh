# Sourced by the other scripts: where the catkin workspace lives and a PATH whose python has rospy.
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
workspace="${EQD_WORKSPACE:-$repo/.workspace}"
# Debian's /usr/bin/python3 has catkin_pkg and rospy; a pyenv python earlier on PATH does not.
export PATH="/usr/bin:/bin:$PATH"
export EXTRACT_QD_REPO="$repo"
