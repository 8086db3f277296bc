"""An example third-party fofly plugin: one optimiser and one robot, found by entry points."""
