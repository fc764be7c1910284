# The scene reader, one way (src/README.md): units → tree → schema → set, read → sections →
# bc → scene (the pipeline); json writes a read scene.
srcs += files('pp_units.c', 'pp_scene_tree.c', 'pp_scene_schema.c', 'pp_scene_set.c',
  'pp_scene_read.c', 'pp_scene_sections.c', 'pp_scene_bc.c', 'pp_scene.c', 'pp_scene_json.c')
