"""The `camdrum` command line: the top layer, which imports every other package."""
