"""Exporters: one module per hydrocode format, each registering itself."""
