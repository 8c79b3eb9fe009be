"""The command lines of the bring-up tools: bad arguments end in one line naming them."""
from __future__ import annotations

import argparse


class OneLineParser(argparse.ArgumentParser):
    """An ArgumentParser whose errors are one line, ``<prog>: <what is wrong>``, with exit code 2."""

    def error(self, message: str) -> None:
        self.exit(2, f'{self.prog}: {message}\n')
