"""The data model: scene, packing, void graph, edge sequences, slip surfaces, fields."""
