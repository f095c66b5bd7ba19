# client: the probebake CLI and editor plugins
add_subdirectory(cli)
# the Blender add-on zip (client/plugins/blender/README.md)
add_subdirectory(plugins/blender)
