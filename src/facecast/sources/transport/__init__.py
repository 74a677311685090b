"""The only socket code in facecast: receivers on a background thread, a bounded ring buffer,
live statistics (CONVENTIONS rule 2: decoders stay pure)."""

from facecast.sources.transport.receiver import Receiver, Stats

__all__ = ["Receiver", "Stats"]
