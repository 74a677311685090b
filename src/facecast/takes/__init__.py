"""Takes: one performance as received (the raw frames, never thrown away) plus metadata, stored as
a single ``.fctake`` file, and the journal that protects a recording while it runs.

Format reference: ``docs/takes.md``.
"""

from facecast.takes.journal import JournalWriter, read_journal
from facecast.takes.take import Take, load_take

__all__ = ["JournalWriter", "Take", "load_take", "read_journal"]
