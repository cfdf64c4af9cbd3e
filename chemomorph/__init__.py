"""Pieces both models share: the --set parser and JSON encoding (config), atomic file
writers (io) and the run trackers (trackers). Nothing here knows the physics."""
