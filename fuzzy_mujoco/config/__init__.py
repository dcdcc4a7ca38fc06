"""Experiment configs: the schema, YAML files, ``--set`` overrides and validation."""
