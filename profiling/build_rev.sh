# Sourced by the profiling scripts that compare builds: build_rev REV TARGET [MESON_OPTION...]
# checks revision REV out into build/same_history/src-<sha> (a git worktree), configures it in
# build/same_history/build-<sha> with the options given (they are applied again to an existing
# folder), builds TARGET there and prints the build folder.  Run from the top of the tree.
build_rev() {
  local rev=$1 target=$2 sha
  shift 2
  sha=$(git rev-parse --short=12 "$rev^{commit}") || return 1
  local cache src bld
  cache=$(pwd)/build/same_history
  src=$cache/src-$sha bld=$cache/build-$sha
  mkdir -p "$cache"
  [ -d "$src" ] || git worktree add --detach "$src" "$sha" >/dev/null 2>&1 || return 1
  if [ ! -f "$bld/build.ninja" ]; then
    meson setup "$bld" "$src" "$@" >/dev/null || return 1
  elif [ $# -gt 0 ]; then
    meson configure "$bld" "$@" >/dev/null || return 1
  fi
  ninja -C "$bld" "$target" >/dev/null || return 1
  echo "$bld"
}
