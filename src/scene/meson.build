srcs += files('pp_units.c', 'pp_scene_tree.c', 'pp_scene_schema.c', 'pp_scene_read.c', 'pp_scene_bc.c',
  'pp_scene.c', 'pp_scene_json.c')
