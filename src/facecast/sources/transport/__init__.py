"""The only socket code in facecast: receivers on a background thread, a bounded ring buffer,
live statistics, and the sender (CONVENTIONS rule 2: decoders stay pure)."""

from facecast.sources.transport.receiver import Receiver, Stats
from facecast.sources.transport.sender import SendResult, send_frames

__all__ = ["Receiver", "SendResult", "Stats", "send_frames"]
