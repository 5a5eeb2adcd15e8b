"""The graph method: path search, strength reduction, FS map, bond strengths."""
