"""Command line interface (``panodic <command>``); only parses arguments and calls pipelines."""
