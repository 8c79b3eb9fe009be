"""The one exception of omnibase_bag."""
from __future__ import annotations


class BagError(ValueError):
    """A bag that cannot be read or written; the message is one line naming the file and the fault."""
