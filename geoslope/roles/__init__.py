"""The plugin contract: role base classes, hook specs, the registry, method presets."""
