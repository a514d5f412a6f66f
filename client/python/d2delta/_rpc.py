"""google.rpc's Status and ErrorInfo messages, wherever they come from.

The wheel ships no top-level `google` package (docs/dev/design.md, "The Python
SDK 1.0"): when googleapis-common-protos is installed, its
google.rpc modules are the ones registered in protobuf's descriptor pool, and
we use them; a second registration of google/rpc/status.proto with other
bytes would fail ("File already exists in database"). Otherwise our private
copy, d2delta._google_rpc, generated from the same .proto files.
"""

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    from d2delta._google_rpc import error_details_pb2, status_pb2
else:
    try:
        from google.rpc import error_details_pb2, status_pb2
    except ImportError:
        from d2delta._google_rpc import error_details_pb2, status_pb2

__all__ = ["error_details_pb2", "status_pb2"]
