# client: the probebake CLI and editor plugins
add_subdirectory(cli)
