# Sourced by the scripts: where Pickball keeps its Blender builds (outside the checkout).
PICKBALL_CACHE=${PICKBALL_CACHE:-${XDG_CACHE_HOME:-$HOME/.cache}/pickball}
export PICKBALL_CACHE
