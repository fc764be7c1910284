# The library, folder by folder from the lowest layer up (src/README.md: what each folder does
# and what it may include).  src/cli/main.c, the command, is built by the top-level meson.build.
foreach layer : ['base', 'solve', 'scene', 'geometry', 'physics', 'io', 'run']
  subdir(layer)
endforeach
