"""Configuration as data: one dataclass per section, loaded from the package's YAML files."""
