"""What every part of the asyncio client stands on (the counterpart of
d2delta._base): the stubs on a grpc.aio channel, the per-call timeout, the
lease in use, and the two ways to call (awaited unary, async stream)."""

from typing import (TYPE_CHECKING, Any, AsyncIterator, Callable, Optional,
                    TypeVar)

import grpc
import grpc.aio

from .._errors import D2DeltaError
from .._ops import Stubs, Unary

if TYPE_CHECKING:
    from ._lease import Lease

T = TypeVar("T")
C = TypeVar("C", bound=type)


def docs_from(sync_class: type) -> Callable[[C], C]:
    """Gives each public method of the decorated class without a docstring
    the docstring of the sync client's method of that name: one text for
    both clients (they take the same arguments, in the same units)."""
    def decorate(cls: C) -> C:
        for name, member in vars(cls).items():
            source = getattr(sync_class, name, None)
            if not name.startswith("_") and callable(member) and \
                    member.__doc__ is None and source is not None:
                member.__doc__ = source.__doc__
        return cls
    return decorate


class AsyncBase:
    def __init__(self, channel: grpc.aio.Channel, timeout: float) -> None:
        self._channel = channel
        self._timeout = timeout
        self._stubs = Stubs(channel)
        self._lease: Optional["Lease"] = None
        # Set by close(), as d2delta.Robot's: the CANCELLED of the streams
        # the closing channel ends is ours.
        self._closing = False

    @property
    def _lease_id(self) -> str:
        return self._lease.lease_id if self._lease is not None else ""

    def _lease_for_call(self) -> str:
        """As d2delta.Robot's: LeaseLostError if the lease's heartbeat
        failed."""
        return self._lease.check() if self._lease is not None else ""

    async def _call(self, method: Any, request: Any,
                    timeout: Optional[float] = None) -> Any:
        try:
            return await method(request, timeout=timeout if timeout is not None
                                else self._timeout)
        except grpc.RpcError as error:
            raise D2DeltaError.from_rpc_error(error) from None

    async def _run(self, op: Unary[T], timeout: Optional[float] = None) -> T:
        return op.shape(await self._call(self._stubs.method(op), op.request,
                                         timeout))

    async def _stream(self, call: Any, request: Any,
                      timeout_s: Optional[float]) -> AsyncIterator[Any]:
        """The messages of a streaming call: no total timeout unless
        `timeout_s`; ends quietly when cancelled by us (close()), raises a
        CANCELLED of the server or a proxy (CallCancelledError)."""
        stream = call(request, timeout=timeout_s)
        try:
            async for message in stream:
                yield message
        except grpc.RpcError as error:
            if not (error.code() == grpc.StatusCode.CANCELLED
                    and self._closing):
                raise D2DeltaError.from_rpc_error(error) from None
        finally:
            stream.cancel()
