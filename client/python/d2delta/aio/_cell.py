"""Cell calls of the asyncio client: d2delta._cell's, awaited (requests
from d2delta._cell_ops; docstrings from the sync client)."""

from typing import List, Optional, Tuple

from d2delta.v1 import cell_service_pb2 as _c

from .. import _cell_ops as ops
from .._cell import CellMixin as SyncCell
from .._ops import Point
from ._base import AsyncBase, docs_from


@docs_from(SyncCell)
class CellMixin(AsyncBase):
    async def teach(self, name: str, *,
                    joints: Optional[Tuple[float, float]] = None,
                    tcp: Optional[Point] = None, frame: Optional[str] = None,
                    replace: bool = False) -> _c.TaughtPoint:
        return await self._run(ops.teach(name, joints, tcp, frame, replace))

    async def points(self) -> List[_c.TaughtPoint]:
        return await self._run(ops.points())

    async def point(self, name: str) -> _c.TaughtPoint:
        return await self._run(ops.point(name))

    async def rename_point(self, old: str, new: str) -> _c.TaughtPoint:
        return await self._run(ops.rename_point(old, new))

    async def delete_point(self, name: str) -> None:
        await self._run(ops.delete_point(name))

    async def set_frame(self, name: str, x_mm: float, y_mm: float,
                        rotation_rad: float = 0.0, *, replace: bool = False
                        ) -> _c.WorkFrame:
        return await self._run(ops.set_frame(name, x_mm, y_mm, rotation_rad,
                                             replace))

    async def frames(self) -> List[_c.WorkFrame]:
        return await self._run(ops.frames())

    async def delete_frame(self, name: str) -> None:
        await self._run(ops.delete_frame(name))

    async def tool_offset(self) -> Tuple[float, float]:
        return await self._run(ops.tool_offset())

    async def set_tool_offset(self, x_mm: float, y_mm: float
                              ) -> Tuple[float, float]:
        return await self._run(ops.set_tool_offset(x_mm, y_mm))
