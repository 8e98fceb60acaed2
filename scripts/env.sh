# Source me: the environment the suite's nodes and tests run in.
# Needs a finished set-up (./uvms setup). UVMS_ROOT defaults to this repo.
UVMS_ROOT="${UVMS_ROOT:-$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)}"
export UVMS_ROOT
# shellcheck disable=SC1091
source "$UVMS_ROOT/.venv/bin/activate"
# The ROS wheels install their ament index, libraries and CMake files into the venv prefix.
export AMENT_PREFIX_PATH="$UVMS_ROOT/.venv${AMENT_PREFIX_PATH:+:$AMENT_PREFIX_PATH}"
# colcon's setup scripts reference unset variables; relax nounset while sourcing.
_uvms_nounset=0; [[ $- == *u* ]] && _uvms_nounset=1 && set +u
# shellcheck disable=SC1091
source "$UVMS_ROOT/ros2_ws/install/local_setup.bash"
(( _uvms_nounset )) && set -u
unset _uvms_nounset
