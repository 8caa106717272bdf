#!/usr/bin/env python3
"""Tune the controller's gains: the same as ``mjxbot tune`` (see ``--help``)."""

import sys

from mjxbot import cli

if __name__ == "__main__":
    sys.exit(cli.main(["tune", *sys.argv[1:]]))
