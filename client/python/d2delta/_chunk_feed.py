"""The requests of stream_ik built from the caller's chunks, shared by
d2delta.Robot and d2delta.aio.Robot.

gRPC reads a request iterator itself: an exception raised while reading it
(a chunk that is not one-dimensional, the caller's own iterator failing)
makes it cancel the call, and the caller gets UNKNOWN "Exception iterating
requests!" (grpc.aio: asyncio.CancelledError) in place of the error, with
the answers to the chunks before it lost. A ChunkFeed keeps that exception
instead and ends the request stream, so the server answers the chunks it
got; once those answers are in, the client raises the kept exception.
"""

from typing import (Any, AsyncIterable, AsyncIterator, Iterable, Iterator,
                    Optional, Tuple, Union)

import numpy.typing as npt

from d2delta.v1 import kinematics_service_pb2 as _k

from ._kinematics_ops import stream_ik_request

Chunk = Tuple[npt.ArrayLike, npt.ArrayLike]
Chunks = Union[Iterable[Chunk], AsyncIterable[Chunk]]


class ChunkFeed:
    def __init__(self) -> None:
        #: The exception that ended the requests early, if one did.
        self.error: Optional[BaseException] = None

    def requests(self, chunks: Iterable[Chunk]
                 ) -> Iterator[_k.StreamInverseKinematicsRequest]:
        try:
            for x, y in chunks:
                yield stream_ik_request(x, y)
        except Exception as error:  # kept for the caller (module docstring)
            self.error = error

    async def async_requests(self, chunks: Chunks
                             ) -> AsyncIterator[Any]:
        try:
            if isinstance(chunks, AsyncIterable):
                async for x, y in chunks:
                    yield stream_ik_request(x, y)
            else:
                for x, y in chunks:
                    yield stream_ik_request(x, y)
        except Exception as error:  # kept for the caller (module docstring)
            self.error = error

    def raise_error(self) -> None:
        """Raises the kept exception, if any (once the answers are in)."""
        if self.error is not None:
            raise self.error
