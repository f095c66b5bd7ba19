# client: the probebake CLI and editor plugins
