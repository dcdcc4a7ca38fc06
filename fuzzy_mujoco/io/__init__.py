"""Run folders, metrics and packaged resources."""
