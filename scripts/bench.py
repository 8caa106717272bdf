#!/usr/bin/env python3
"""Measure throughput against robots and the C MuJoCo baseline: ``mjxbot bench``."""

import sys

from mjxbot import cli

if __name__ == "__main__":
    sys.exit(cli.main(["bench", *sys.argv[1:]]))
