"""What every part of the sync client stands on: the stubs, the per-call
timeout, the lease in use, and the two ways to call (unary, stream)."""

from typing import TYPE_CHECKING, Any, Iterator, Optional, TypeVar

import grpc

from ._errors import D2DeltaError
from ._ops import Stubs, Unary

if TYPE_CHECKING:
    from ._lease import Lease

T = TypeVar("T")


class SyncBase:
    def __init__(self, channel: grpc.Channel, timeout: float,
                 closable: Optional[grpc.Channel] = None) -> None:
        self._channel = channel
        self._closable = closable if closable is not None else channel
        self._timeout = timeout
        self._stubs = Stubs(channel)
        self._lease: Optional["Lease"] = None
        # Set by close(): the CANCELLED that closing the channel gives the
        # streams still open is ours, and ends them quietly.
        self._closing = False
        # A lease id set by hand (robot._lease_id = ...): tests send ids
        # that are not this client's own.
        self._lease_id_override: Optional[str] = None

    # The stubs by their earlier names (tests and scripts reach them).
    @property
    def _motion(self) -> Any:
        return self._stubs.motion

    @property
    def _debug(self) -> Any:
        return self._stubs.debug

    @property
    def _cell(self) -> Any:
        return self._stubs.cell

    @property
    def _calibration(self) -> Any:
        return self._stubs.calibration

    @property
    def _lease_id(self) -> str:
        """The id of the lease in use, or "" (no check)."""
        if self._lease_id_override is not None:
            return self._lease_id_override
        return self._lease.lease_id if self._lease is not None else ""

    @_lease_id.setter
    def _lease_id(self, lease_id: str) -> None:
        self._lease_id_override = lease_id or None

    def _lease_for_call(self) -> str:
        """The lease id for a call that needs the lease: LeaseLostError if
        its heartbeat failed; "" without one (the server then answers
        LEASE_REQUIRED)."""
        if self._lease_id_override is not None:
            return self._lease_id_override
        return self._lease.check() if self._lease is not None else ""

    def _call(self, method: Any, request: Any,
              timeout: Optional[float] = None) -> Any:
        try:
            return method(request, timeout=timeout if timeout is not None
                          else self._timeout)
        except grpc.RpcError as error:
            raise D2DeltaError.from_rpc_error(error) from None

    def _run(self, op: Unary[T], timeout: Optional[float] = None) -> T:
        """Runs `op` with the per-call timeout (or `timeout`, s)."""
        return op.shape(self._call(self._stubs.method(op), op.request,
                                   timeout))

    def _stream(self, call: Any, request: Any,
                timeout_s: Optional[float]) -> Iterator[Any]:
        """The messages of a streaming call: no total timeout unless
        `timeout_s` (s); ends quietly when cancelled by us (close()), raises
        a CANCELLED of the server or a proxy (CallCancelledError)."""
        stream = call(request, timeout=timeout_s)
        try:
            yield from stream
        except grpc.RpcError as error:
            if not (error.code() == grpc.StatusCode.CANCELLED
                    and self._closing):
                raise D2DeltaError.from_rpc_error(error) from None
        finally:
            stream.cancel()
